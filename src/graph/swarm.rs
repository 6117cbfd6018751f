//! The dragonfly swarm's scene data: how many dragonflies, how fast, and the paths of the two
//! invisible attractors they follow (sums of sine waves), with the range checks a loaded file
//! must pass. Pure data: the GPU stage lives in `gpu::swarm`.

use super::Extra;
use serde::{Deserialize, Serialize};

/// Most dragonflies a graph may ask for (the GPU buffers are sized from the count).
pub const MAX_DRAGONFLIES: u32 = 1 << 20;
/// Most sine waves summed per attractor (they travel in a fixed-size uniform).
pub const MAX_WAVES: usize = 4;
/// Number of attractors (the seed's two flocks).
pub const ATTRACTORS: usize = 2;

/// One sine wave of an attractor path, per axis: `amplitude * sin(frequency * t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "wave")]
pub struct Wave {
    /// World units along X, Y, Z.
    pub amplitude: [f32; 3],
    /// Radians per second along X, Y, Z.
    pub frequency: [f32; 3],
    /// Radians along X, Y, Z.
    #[serde(default)]
    pub phase: [f32; 3],
}

/// The path of one attractor: `center + sum of waves`, relative to the centre of the volume's
/// current window (so the flocks roam along with the rock).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "attractor")]
pub struct Attractor {
    /// Offset from the window's centre, world units.
    #[serde(default)]
    pub center: [f32; 3],
    /// Up to [`MAX_WAVES`] waves.
    #[serde(default)]
    pub waves: Vec<Wave>,
}

impl Attractor {
    /// Offset from the window's centre at time `t_s`.
    pub fn offset_at(&self, t_s: f32) -> [f32; 3] {
        let mut p = self.center;
        for w in &self.waves {
            for (k, c) in p.iter_mut().enumerate() {
                *c += w.amplitude[k] * (w.frequency[k] * t_s + w.phase[k]).sin();
            }
        }
        p
    }
}

/// The swarm section of a graph file.
#[derive(Debug, Clone, PartialEq)]
pub struct Swarm {
    /// Number of dragonflies; 0 switches the swarm off.
    pub count: u32,
    /// Top speed, world units per second.
    pub speed: f32,
    /// Body length, world units.
    pub size: f32,
    /// Seed of the dragonflies' starting places and random choices.
    pub seed: u32,
    /// The two attractor paths.
    pub attractors: Vec<Attractor>,
    /// Fields this version does not know.
    pub extra: Extra,
}

impl Default for Swarm {
    fn default() -> Self {
        let wave = |amplitude, frequency, phase| Wave {
            amplitude,
            frequency,
            phase,
        };
        Swarm {
            count: 2000,
            speed: 0.6,
            size: 0.08,
            seed: 1,
            attractors: vec![
                // In the channel through the middle of the rock.
                Attractor {
                    center: [0.0, 0.6, 0.0],
                    waves: vec![
                        wave([0.55, 1.1, 0.5], [0.23, 0.11, 0.29], [0.0, 0.0, 1.3]),
                        wave([0.15, 0.3, 0.2], [0.71, 0.37, 0.53], [2.0, 1.0, 0.5]),
                    ],
                },
                // Outside the rock, on the side the default camera looks from.
                Attractor {
                    center: [0.72, -0.5, 0.72],
                    waves: vec![
                        wave([0.18, 1.0, 0.18], [0.19, 0.13, 0.17], [2.5, 1.7, 0.2]),
                        wave([0.08, 0.25, 0.08], [0.61, 0.43, 0.83], [0.3, 2.2, 1.1]),
                    ],
                },
            ],
            extra: Extra::new(),
        }
    }
}

fn finite_in(what: &str, v: f32, lo: f32, hi: f32) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{what} is {v}; expected a number in [{lo}, {hi}]"));
    }
    if v < lo || v > hi {
        return Err(format!("{what} = {v} is out of range [{lo}, {hi}]"));
    }
    Ok(())
}

impl Swarm {
    /// Checks every value: finite and within the ranges the GPU stage is built for. The message
    /// names the field, e.g. `swarm.attractors[1].waves[0].frequency[2] is NaN`.
    pub fn check(&self) -> Result<(), String> {
        if self.count > MAX_DRAGONFLIES {
            return Err(format!(
                "swarm.count = {} is more than the {MAX_DRAGONFLIES} dragonflies a scene holds",
                self.count
            ));
        }
        if !(self.speed.is_finite() && self.speed > 0.0 && self.speed <= 10.0) {
            return Err(format!(
                "swarm.speed = {}; expected world units per second in (0, 10]",
                self.speed
            ));
        }
        if !(self.size.is_finite() && self.size > 0.0 && self.size <= 0.5) {
            return Err(format!(
                "swarm.size = {}; expected a body length in (0, 0.5] world units",
                self.size
            ));
        }
        if self.seed >= 1 << 24 {
            return Err(format!(
                "swarm.seed = {} is too large (the largest is {})",
                self.seed,
                (1u32 << 24) - 1
            ));
        }
        if self.attractors.len() != ATTRACTORS {
            return Err(format!(
                "swarm.attractors has {} paths; the swarm follows exactly {ATTRACTORS}",
                self.attractors.len()
            ));
        }
        for (i, a) in self.attractors.iter().enumerate() {
            for (k, c) in a.center.iter().enumerate() {
                finite_in(
                    &format!("swarm.attractors[{i}].center[{k}]"),
                    *c,
                    -10.0,
                    10.0,
                )?;
            }
            if a.waves.len() > MAX_WAVES {
                return Err(format!(
                    "swarm.attractors[{i}] has {} waves; at most {MAX_WAVES} are summed",
                    a.waves.len()
                ));
            }
            for (j, w) in a.waves.iter().enumerate() {
                let at = format!("swarm.attractors[{i}].waves[{j}]");
                for k in 0..3 {
                    finite_in(&format!("{at}.amplitude[{k}]"), w.amplitude[k], -10.0, 10.0)?;
                    finite_in(
                        &format!("{at}.frequency[{k}]"),
                        w.frequency[k],
                        -100.0,
                        100.0,
                    )?;
                    finite_in(&format!("{at}.phase[{k}]"), w.phase[k], -1000.0, 1000.0)?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_bad_values_are_named() {
        assert_eq!(Swarm::default().check(), Ok(()));
        let s = Swarm {
            speed: f32::NAN,
            ..Default::default()
        };
        assert!(s.check().unwrap_err().contains("swarm.speed"));
        let mut s = Swarm::default();
        s.attractors[1].waves[0].frequency[2] = f32::INFINITY;
        let e = s.check().unwrap_err();
        assert!(
            e.contains("swarm.attractors[1].waves[0].frequency[2] is inf"),
            "{e}"
        );
        let s = Swarm {
            count: u32::MAX,
            ..Default::default()
        };
        assert!(s.check().unwrap_err().contains("swarm.count"));
        let mut s = Swarm::default();
        s.attractors.pop();
        assert!(s.check().unwrap_err().contains("exactly 2"));
    }

    #[test]
    fn attractor_paths_are_sums_of_sines() {
        let a = Attractor {
            center: [0.1, 0.2, 0.3],
            waves: vec![Wave {
                amplitude: [1.0, 0.0, 2.0],
                frequency: [1.0, 1.0, 0.5],
                phase: [0.0, 0.0, 0.0],
            }],
        };
        let p = a.offset_at(std::f32::consts::FRAC_PI_2);
        assert!((p[0] - 1.1).abs() < 1e-6 && (p[1] - 0.2).abs() < 1e-6);
        assert!((p[2] - (0.3 + 2.0 * (std::f32::consts::FRAC_PI_4).sin())).abs() < 1e-6);
    }
}
