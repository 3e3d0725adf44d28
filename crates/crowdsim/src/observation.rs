//! The observation of SPEC section 3: 9 laser scans (6 past, 3 predicted frames of the
//! humans) and a 5-number vector, all in one local frame.

use crate::frame::LocalFrame;
use crate::laser::{lower_by_discs, BEAMS};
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
///   sees the obstacles: each reading is the smaller of the discs' and the walls'.
/// * `vector` - [`VECTOR_LEN`] floats.
///
/// # Performance
/// No allocation: positions are moved into the frame lazily, disc by disc. The walls
/// are scanned once, first, and each channel starts from their readings, so a disc
/// behind a wall is trimmed like one behind a nearer disc. Where some wall reads 0 (the
/// origin inside or on an obstacle) the channels start from the range and take the
/// walls' minimum after, so that a signed zero combines exactly as `f32::min` does.
pub fn render(input: &ObservationInput<'_>, laser: &mut [f32], vector: &mut [f32]) {
    let frame = input.frame;
    let range = input.laser_range as f32;
    let walls = (!input.obstacles.is_empty()).then(|| {
        let mut walls = [range; BEAMS];
        input.obstacles.scan(&frame, input.laser_range, &mut walls);
        walls
    });
    // Every wall reading positive: starting from the walls gives each beam `min(discs,
    // walls)` exactly (equal positive floats have equal bits). Otherwise the walls'
    // minimum is taken after the discs, as `f32::min` combines signed zeros.
    let (start, lower_after) = match walls {
        Some(walls) if walls.iter().all(|&w| w > 0.0) => (Some(walls), None),
        walls => (None, walls),
    };
    let channels = laser[..CHANNELS * BEAMS].chunks_exact_mut(BEAMS);
    for (c, channel) in channels.enumerate() {
        match &start {
            Some(walls) => channel.copy_from_slice(walls),
            None => channel.fill(range),
        }
        let humans = input.humans.iter();
        if c < HISTORY_FRAMES {
            let positions = input.history.frame(HISTORY_FRAMES - 1 - c);
            let discs = positions.iter().zip(humans).filter(|(p, _)| p.x.is_finite());
            lower_by_discs(discs.map(|(&p, h)| (frame.point_to_local(p), h.params.radius)), input.laser_range, channel);
        } else {
            let lead = (c - HISTORY_FRAMES + 1) as f64 * input.dt;
            let discs = input.history.frame(0).iter().zip(humans).filter(|(p, _)| p.x.is_finite());
            lower_by_discs(
                discs.map(|(&p, h)| (frame.point_to_local(p + h.velocity * lead), h.params.radius)),
                input.laser_range,
                channel,
            );
        }
        if let Some(walls) = &lower_after {
            for (o, &w) in channel.iter_mut().zip(walls) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::scan_discs;
    use crate::SimRng;

    /// `render`'s laser as it was first written: each channel scanned against the discs
    /// alone from the range, then lowered to the walls' readings with `f32::min`.
    fn laser_discs_then_walls(input: &ObservationInput<'_>) -> Vec<f32> {
        let mut laser = vec![0.0f32; LASER_LEN];
        let frame = input.frame;
        let radius = |h: &orca::Agent| h.params.radius;
        for c in 0..CHANNELS {
            let discs: Vec<(Vec2, f64)> = if c < HISTORY_FRAMES {
                let positions = input.history.frame(HISTORY_FRAMES - 1 - c);
                positions
                    .iter()
                    .zip(input.humans)
                    .filter(|(p, _)| p.x.is_finite())
                    .map(|(&p, h)| (p, radius(h)))
                    .collect()
            } else {
                let lead = (c - HISTORY_FRAMES + 1) as f64 * input.dt;
                let now = input.history.frame(0).iter().zip(input.humans).filter(|(p, _)| p.x.is_finite());
                now.map(|(&p, h)| (p + h.velocity * lead, radius(h))).collect()
            };
            let local = discs.into_iter().map(|(p, r)| (frame.point_to_local(p), r));
            scan_discs(local, input.laser_range, &mut laser[c * BEAMS..(c + 1) * BEAMS]);
        }
        let mut walls = [input.laser_range as f32; BEAMS];
        input.obstacles.scan(&frame, input.laser_range, &mut walls);
        for channel in laser.chunks_exact_mut(BEAMS) {
            for (o, &w) in channel.iter_mut().zip(&walls) {
                *o = o.min(w);
            }
        }
        laser
    }

    #[test]
    fn channels_started_from_the_walls_equal_discs_then_walls_bit_for_bit() {
        let square = |x: f64, y: f64, s: f64| vec![[x, y], [x + s, y], [x + s, y + s], [x, y + s], [x, y]];
        let obstacles =
            Obstacles::new(&[square(-3.0, -1.0, 1.5), square(1.0, 2.0, 1.0), square(2.5, -3.0, 2.0)]).unwrap();
        let mut rng = SimRng::new(11, 3);
        let (mut laser, mut vector) = (vec![0.0f32; LASER_LEN], [0.0f32; VECTOR_LEN]);
        let (mut walled, mut zeroed) = (0, 0);
        for case in 0..400 {
            let humans: Vec<orca::Agent> = (0..1 + case % 25)
                .map(|_| {
                    let params = orca::AgentParams { radius: rng.uniform(0.2, 0.5), ..orca::AgentParams::default() };
                    let p = Vec2::new(rng.uniform(-6.0, 6.0), rng.uniform(-6.0, 6.0));
                    orca::Agent {
                        velocity: Vec2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)),
                        ..orca::Agent::new(p, params)
                    }
                })
                .collect();
            let mut history = History::default();
            history.reset(humans.iter().map(|h| h.position));
            for step in 0..case % 8 {
                // Humans drift; one is absent now and then (NaN).
                history.push(humans.iter().enumerate().map(|(i, h)| {
                    if (i + step) % 9 == 4 {
                        Vec2::repeat(f64::NAN)
                    } else {
                        h.position + h.velocity * (0.25 * (step + 1) as f64)
                    }
                }));
            }
            // Robots in the open, next to walls, inside a pillar (every wall reads 0) and
            // on a pillar's edge.
            let origin = match case % 10 {
                0 => Vec2::new(-2.0, -0.5),
                1 => Vec2::new(1.0, 2.5),
                _ => Vec2::new(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)),
            };
            let input = ObservationInput {
                frame: LocalFrame::toward(origin, Vec2::new(rng.uniform(-9.0, 9.0), 9.0), Vec2::new(0.0, 1.0)),
                target: Vec2::new(0.0, 9.0),
                robot_velocity: Vec2::new(0.3, -0.2),
                goal: Vec2::new(0.0, 9.0),
                history: &history,
                humans: &humans,
                obstacles: &obstacles,
                dt: 0.25,
                laser_range: if case % 7 == 0 { 2.0 } else { 6.0 },
            };
            render(&input, &mut laser, &mut vector);
            let expected = laser_discs_then_walls(&input);
            for (k, (got, want)) in laser.iter().zip(&expected).enumerate() {
                assert_eq!(got.to_bits(), want.to_bits(), "case {case}, channel {}, beam {}", k / BEAMS, k % BEAMS);
            }
            walled += laser.iter().zip(&expected).filter(|(&g, _)| g < input.laser_range as f32).count();
            zeroed += usize::from(laser.iter().all(|&g| g == 0.0));
        }
        assert!(walled > 100_000 && zeroed >= 40, "too few hits to test anything: {walled} hits, {zeroed} zeroed");
    }
}
