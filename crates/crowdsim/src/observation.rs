//! The observation of SPEC section 3: 9 laser scans (6 past, 3 predicted frames of the
//! humans) and a 5-number vector, all in one local frame.

use crate::frame::LocalFrame;
use crate::laser::{scan_discs, BEAMS};
use crate::obstacles::Obstacles;
use crate::Vec2;

/// Frames of human positions kept: steps `t-5 ..= t`.
pub const HISTORY_FRAMES: usize = 6;
/// Constant-velocity frames predicted: steps `t+1 ..= t+3`.
pub const PREDICTED_FRAMES: usize = 3;
/// Laser channels: history oldest first, then predictions nearest first.
pub const CHANNELS: usize = HISTORY_FRAMES + PREDICTED_FRAMES;
/// `f32`s in one observation's laser part: `CHANNELS x BEAMS`, channel-major.
pub const LASER_LEN: usize = CHANNELS * BEAMS;
/// `f32`s in one observation's vector part: target `(x, y)`, robot velocity `(x, y)`,
/// both in the local frame, then the distance to the final goal.
pub const VECTOR_LEN: usize = 5;

/// The last [`HISTORY_FRAMES`] frames of human positions, a ring buffer.
#[derive(Debug, Clone, Default)]
pub struct History {
    humans: usize,
    /// `HISTORY_FRAMES * humans` positions, frame-major.
    frames: Vec<Vec2>,
    /// Slot of the newest frame.
    newest: usize,
}

impl History {
    /// Starts an episode: every slot holds the initial positions, so the oldest
    /// available frame repeats until [`HISTORY_FRAMES`] steps exist.
    pub fn reset(&mut self, positions: impl ExactSizeIterator<Item = Vec2> + Clone) {
        self.humans = positions.len();
        self.frames.clear();
        for _ in 0..HISTORY_FRAMES {
            self.frames.extend(positions.clone());
        }
        self.newest = HISTORY_FRAMES - 1;
    }

    /// Records the positions after a step, dropping the oldest frame.
    pub fn push(&mut self, positions: impl Iterator<Item = Vec2>) {
        self.newest = (self.newest + 1) % HISTORY_FRAMES;
        let slot = &mut self.frames[self.newest * self.humans..(self.newest + 1) * self.humans];
        for (s, p) in slot.iter_mut().zip(positions) {
            *s = p;
        }
    }

    /// Frame `age` steps ago (0 = newest, up to `HISTORY_FRAMES - 1`).
    pub fn frame(&self, age: usize) -> &[Vec2] {
        let slot = (self.newest + HISTORY_FRAMES - age) % HISTORY_FRAMES;
        &self.frames[slot * self.humans..(slot + 1) * self.humans]
    }
}

/// What an observation is rendered from.
#[derive(Debug, Clone, Copy)]
pub struct ObservationInput<'a> {
    /// The local frame (robot position, `+y` toward the target).
    pub frame: LocalFrame,
    /// The point `+y` aims at (world).
    pub target: Vec2,
    /// Robot velocity (world).
    pub robot_velocity: Vec2,
    /// The robot's final goal (world).
    pub goal: Vec2,
    /// Human position history; a human absent from a frame has a NaN position there,
    /// and the laser does not see it.
    pub history: &'a History,
    /// The humans now; their velocities give the predicted frames, their ORCA radii
    /// the discs the laser sees.
    pub humans: &'a [orca::Agent],
    /// The static obstacles, the same in every channel.
    pub obstacles: &'a Obstacles,
    /// Seconds per step, for the predicted frames.
    pub dt: f64,
    /// Laser range.
    pub laser_range: f64,
}

/// Writes one observation.
///
/// # Arguments
/// * `laser` - [`LASER_LEN`] floats, channel-major: channel `c` is
///   `laser[c * BEAMS..(c + 1) * BEAMS]`; channels `0..6` are the frames at `t-5..=t`,
///   `6..9` the predictions `p + k * dt * v` for `k = 1, 2, 3`; every channel also
///   sees the obstacles.
/// * `vector` - [`VECTOR_LEN`] floats.
///
/// # Performance
/// No allocation: positions are moved into the frame lazily, disc by disc.
pub fn render(input: &ObservationInput<'_>, laser: &mut [f32], vector: &mut [f32]) {
    let frame = input.frame;
    for c in 0..HISTORY_FRAMES {
        let positions = input.history.frame(HISTORY_FRAMES - 1 - c);
        scan_discs(
            positions
                .iter()
                .zip(input.humans)
                .filter(|(p, _)| p.x.is_finite())
                .map(|(&p, h)| (frame.point_to_local(p), h.params.radius)),
            input.laser_range,
            &mut laser[c * BEAMS..(c + 1) * BEAMS],
        );
    }
    let now = input.history.frame(0);
    for k in 1..=PREDICTED_FRAMES {
        let c = HISTORY_FRAMES + k - 1;
        let lead = k as f64 * input.dt;
        scan_discs(
            now.iter()
                .zip(input.humans)
                .filter(|(p, _)| p.x.is_finite())
                .map(|(&p, h)| (frame.point_to_local(p + h.velocity * lead), h.params.radius)),
            input.laser_range,
            &mut laser[c * BEAMS..(c + 1) * BEAMS],
        );
    }
    if !input.obstacles.is_empty() {
        let mut walls = [input.laser_range as f32; BEAMS];
        input.obstacles.scan(&frame, input.laser_range, &mut walls);
        for channel in laser[..CHANNELS * BEAMS].chunks_exact_mut(BEAMS) {
            for (o, &w) in channel.iter_mut().zip(&walls) {
                *o = o.min(w);
            }
        }
    }
    let target = frame.point_to_local(input.target);
    let velocity = frame.vector_to_local(input.robot_velocity);
    vector[0] = target.x as f32;
    vector[1] = target.y as f32;
    vector[2] = velocity.x as f32;
    vector[3] = velocity.y as f32;
    vector[4] = (input.goal - frame.origin()).norm() as f32;
}
