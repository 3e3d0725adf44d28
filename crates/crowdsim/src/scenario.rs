//! Scenario names and the rule that turns a name into a generator seed.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::rng::{splitmix64, Fnv1a64, SimRng};
use crate::{SceneConfig, SceneKind, SimError};

/// Which family of seeds a scenario comes from, so that training, validation and test
/// episodes never share a layout even when their seed numbers coincide.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stream {
    /// Training episodes.
    Train,
    /// Validation episodes (model selection).
    Val,
    /// Test episodes (reported numbers).
    Test,
}

impl Stream {
    /// Every stream.
    pub const ALL: [Stream; 3] = [Stream::Train, Stream::Val, Stream::Test];

    /// The stream's name.
    pub fn name(self) -> &'static str {
        match self {
            Stream::Train => "train",
            Stream::Val => "val",
            Stream::Test => "test",
        }
    }
}

impl fmt::Display for Stream {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Stream {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, SimError> {
        Stream::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| SimError::UnknownStream { name: s.to_owned() })
    }
}

/// The full name of one episode layout: `(scene, size, humans, stream, seed)`.
///
/// The name seeds the generator, so with the same config it fixes the episode. Other
/// config fields do not enter it: most (ORCA parameters, rewards, the laser) change
/// what happens in the episode, not its layout; the layout rules themselves (radii,
/// `start_noise`, `separation_margin`, `inner_humans`, `min_robot_travel`, `max_tries`)
/// decide how the same random numbers become starts and goals, so changing one of
/// them gives another layout under the same name. The crowd fields (`human_radius_max`,
/// `human_v_pref_max`, `standing_share`, `human_regoal`) draw from the same generator
/// in a fixed order (see [`crate::generate`]), so they too give another episode under
/// the same name, and none at their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The scene.
    pub scene: SceneKind,
    /// The scene size (m).
    pub size: f64,
    /// The number of humans.
    pub humans: usize,
    /// The seed family.
    pub stream: Stream,
    /// The seed within the family.
    pub seed: u64,
}

/// Domain separator of the seed hash; bump the `v1` to re-key every scenario on purpose.
const SEED_DOMAIN: &[u8] = b"hrlnav/crowdsim/scenario/v1";

impl Scenario {
    /// The scenario of `config`'s scene, size and human count in `stream` at `seed`.
    pub fn new(config: &SceneConfig, stream: Stream, seed: u64) -> Self {
        Scenario { scene: config.scene, size: config.size, humans: config.humans, stream, seed }
    }

    /// The 64-bit key of the name: FNV-1a 64 over the bytes
    /// `"hrlnav/crowdsim/scenario/v1" 0x00 scene-name 0x00 size.to_bits() (8 bytes LE)
    /// humans (u64, 8 bytes LE) stream-name 0x00 seed (u64, 8 bytes LE)`.
    pub fn key(&self) -> u64 {
        let mut h = Fnv1a64::new();
        h.write(SEED_DOMAIN);
        h.write(&[0]);
        h.write(self.scene.name().as_bytes());
        h.write(&[0]);
        h.write_f64(self.size);
        h.write_u64(self.humans as u64);
        h.write(self.stream.name().as_bytes());
        h.write(&[0]);
        h.write_u64(self.seed);
        h.finish()
    }

    /// The scenario's generator: with `s = key()`, four successive SplitMix64 outputs
    /// `x1..x4` from state `s` give PCG64's `state = x1 << 64 | x2` and
    /// `stream = x3 << 64 | x4` (`rand_pcg::Pcg64::new(state, stream)`).
    pub fn rng(&self) -> SimRng {
        let mut s = self.key();
        let x1 = splitmix64(&mut s);
        let x2 = splitmix64(&mut s);
        let x3 = splitmix64(&mut s);
        let x4 = splitmix64(&mut s);
        SimRng::new((u128::from(x1) << 64) | u128::from(x2), (u128::from(x3) << 64) | u128::from(x4))
    }
}

impl fmt::Display for Scenario {
    /// `scene/size/humans/stream/seed`, e.g. `circle/8/5/test/17`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}/{}/{}/{}", self.scene, self.size, self.humans, self.stream, self.seed)
    }
}
