//! Per-episode accumulators for SPEC section 5's metrics.

use serde::{Deserialize, Serialize};

/// How an episode stands. The numeric codes are the batch's `events` codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Outcome {
    /// Still going.
    Running = 0,
    /// The robot's centre came within its radius of its goal.
    Success = 1,
    /// The robot's disc overlapped a human's (surface distance < 0).
    Collision = 2,
    /// `time_limit` was reached first.
    Timeout = 3,
}

impl Outcome {
    /// Every outcome, in code order (`ALL[k] as u8 == k`).
    pub const ALL: [Outcome; 4] = [Outcome::Running, Outcome::Success, Outcome::Collision, Outcome::Timeout];

    /// Whether the episode has ended.
    pub fn is_done(self) -> bool {
        self != Outcome::Running
    }

    /// Gymnasium's `terminated`: a true end of the task (success or collision).
    pub fn terminated(self) -> bool {
        matches!(self, Outcome::Success | Outcome::Collision)
    }

    /// Gymnasium's `truncated`: cut off by the time limit.
    pub fn truncated(self) -> bool {
        self == Outcome::Timeout
    }

    /// The lowercase name (`running`, `success`, `collision`, `timeout`).
    pub const fn name(self) -> &'static str {
        match self {
            Outcome::Running => "running",
            Outcome::Success => "success",
            Outcome::Collision => "collision",
            Outcome::Timeout => "timeout",
        }
    }
}

/// One episode's running metrics; final once [`EpisodeMetrics::outcome`] is done.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// How the episode stands.
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: u32,
    /// Simulated time (s): `steps * dt`, the navigation time once successful.
    pub time: f64,
    /// `sum over steps |v_t|^2` of the executed robot velocity (unit mass, no `dt`).
    pub energy: f64,
    /// `sum over steps |p_t - p_{t-1}|` (m).
    pub path_length: f64,
    /// Smallest robot-human surface distance after any step (m; infinite before the
    /// first step or without humans).
    pub min_distance: f64,
    /// Steps whose surface distance was below `discomfort_dist` (0.2 m).
    pub discomfort_steps: u32,
}

impl Default for EpisodeMetrics {
    fn default() -> Self {
        EpisodeMetrics {
            outcome: Outcome::Running,
            steps: 0,
            time: 0.0,
            energy: 0.0,
            path_length: 0.0,
            min_distance: f64::INFINITY,
            discomfort_steps: 0,
        }
    }
}

impl EpisodeMetrics {
    /// Number of `f64`s [`EpisodeMetrics::write`] emits.
    pub const LEN: usize = 7;

    /// Names of the `f64`s [`EpisodeMetrics::write`] emits, in order (the fields' names).
    pub const NAMES: [&'static str; Self::LEN] =
        ["outcome", "steps", "time", "energy", "path_length", "min_distance", "discomfort_steps"];

    /// Accounts for one step.
    ///
    /// # Arguments
    /// * `speed_sq` - `|v_t|^2` of the executed velocity.
    /// * `moved` - `|p_t - p_{t-1}|`.
    /// * `d_min` - surface distance after the step.
    pub fn record(&mut self, time: f64, speed_sq: f64, moved: f64, d_min: f64, discomfort_dist: f64) {
        self.steps += 1;
        self.time = time;
        self.energy += speed_sq;
        self.path_length += moved;
        self.min_distance = self.min_distance.min(d_min);
        if d_min < discomfort_dist {
            self.discomfort_steps += 1;
        }
    }

    /// Writes `[outcome code, steps, time, energy, path_length, min_distance,
    /// discomfort_steps]` ([`EpisodeMetrics::NAMES`]) as `f64`s (for a flat numpy row).
    pub fn write(&self, out: &mut [f64]) {
        out[0] = f64::from(self.outcome as u8);
        out[1] = f64::from(self.steps);
        out[2] = self.time;
        out[3] = self.energy;
        out[4] = self.path_length;
        out[5] = self.min_distance;
        out[6] = f64::from(self.discomfort_steps);
    }
}
