//! Options shared by the commands that reconstruct and plan: the membrane's integrator and
//! attraction, the hand's fingers, k_cm and the mode (flags over `--config FILE.toml`).

use super::config::Config;
use anyhow::{bail, Result};
use pvgrasp::grasp::{GraspOptions, Mode};
use pvgrasp::hand::{Hand, PreshapeOptions};
use pvgrasp::membrane::Integrator;
use pvgrasp::planner::PlannerParams;
use pvgrasp::reconstruction::ReconstructionOptions;
use std::path::PathBuf;

/// How the membrane evolves (§IV).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MembraneIntegrator {
    /// Projected over-relaxation to the membrane's equilibrium (default; tens of sweeps).
    Relaxation,
    /// The paper's explicit Euler with the decaying repulsion (thousands of steps).
    Euler,
}

/// The reconstruction's options (over `--config`).
#[derive(clap::Args, Clone, Debug)]
pub struct ReconstructionArgs {
    /// How the membrane evolves [default: relaxation].
    #[arg(long, value_enum)]
    pub membrane: Option<MembraneIntegrator>,
    /// Beyond the paper: pull the membrane into the concavities of the visual hull with this
    /// force (N, e.g. 0.01; relaxation only). 0 is the paper's membrane [default: 0].
    #[arg(long, value_parser = non_negative)]
    pub attraction: Option<f64>,
}

pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a finite number ≥ 0")),
    }
}

pub fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a finite number > 0")),
    }
}

impl ReconstructionArgs {
    /// The flags over `config`.
    pub fn apply(&self, config: &mut Config) {
        if let Some(m) = self.membrane {
            config.membrane.integrator = match m {
                MembraneIntegrator::Relaxation => Integrator::Relaxation,
                MembraneIntegrator::Euler => Integrator::Euler,
            };
        }
        if let Some(a) = self.attraction {
            config.membrane.attraction = a;
        }
    }
}

/// How the stages run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Reconstruction and planning side by side on two threads (the paper's method).
    Parallel,
    /// Reconstruct to equilibrium, then plan (the paper's "classical serial approach").
    Serial,
}

/// The grasp planner's options (over `--config`).
#[derive(clap::Args, Clone, Debug)]
pub struct PlanningArgs {
    /// How many fingers grasp (the hand's first N, unless --finger-set names them) [default: 3].
    #[arg(long, value_parser = clap::value_parser!(u8).range(2..=6))]
    pub fingers: Option<u8>,
    /// The fingers that grasp, by name or index, in order round the approach (e.g. f0,f1,f2).
    #[arg(long, value_delimiter = ',')]
    pub finger_set: Option<Vec<String>>,
    /// k_cm, the pull of the grasp plane toward the centre of mass (§V-B; 0 lets it go).
    #[arg(long, value_parser = non_negative)]
    pub k_cm: Option<f64>,
    /// Parallel (default) or serial.
    #[arg(long, value_enum)]
    pub mode: Option<ModeArg>,
    /// A TOML file with any of the pipeline's parameters (see `--print-config`); flags
    /// override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub quality: super::quality::QualityArgs,
}

impl PlanningArgs {
    /// The configuration: the defaults, `--config` over them, the flags over that.
    pub fn config(&self, reconstruction: &ReconstructionArgs) -> Result<Config> {
        let mut config = match &self.config {
            Some(path) => Config::load(path)?,
            None => Config::default(),
        };
        reconstruction.apply(&mut config);
        if let Some(k) = self.k_cm {
            config.gains.k_cm = k;
        }
        if let Some(m) = self.mode {
            config.mode = match m {
                ModeArg::Parallel => Mode::Parallel,
                ModeArg::Serial => Mode::Serial,
            };
        }
        if let Some(names) = &self.finger_set {
            config.fingers = Some(names.clone());
        }
        config.quality = self.quality.over(config.quality);
        if let Some(n) = self.fingers {
            if self.finger_set.is_none() {
                config.fingers = Some((0..n).map(|k| k.to_string()).collect());
            }
        }
        config.check()?;
        Ok(config)
    }

    /// The grasp options for `hand` from the configuration.
    pub fn options(&self, hand: &Hand, config: &Config) -> Result<GraspOptions> {
        let mut opts = GraspOptions::with_fingers(3);
        opts.mode = config.mode;
        opts.reconstruction = ReconstructionOptions {
            membrane: config.membrane.clone(),
            ..config.reconstruction.clone()
        };
        opts.planner = PlannerParams {
            gains: config.gains.clone(),
            barrier: config.barrier.clone(),
            ..config.planner.clone()
        };
        opts.preshape = PreshapeOptions {
            safety_distance: config.planner.safety_distance,
            ..config.preshape.clone()
        };
        opts.trajectory = config.trajectory.clone();
        opts.quality = config.quality;
        opts.grip = config.grip;
        if let Some(names) = &config.fingers {
            opts.fingers = names
                .iter()
                .map(|n| finger_index(hand, n))
                .collect::<Result<_>>()?;
        }
        if opts.fingers.len() > hand.fingers.len() {
            bail!(
                "--fingers {}: the hand {} has {} fingers",
                opts.fingers.len(),
                hand.name,
                hand.fingers.len()
            );
        }
        let mut unique = opts.fingers.clone();
        unique.sort();
        unique.dedup();
        if unique.len() != opts.fingers.len() || opts.fingers.len() < 2 {
            bail!(
                "fingers: name at least two, each once (got {:?})",
                config.fingers
            );
        }
        Ok(opts)
    }
}

/// The index of finger `name` (its name, or its index) in `hand`.
fn finger_index(hand: &Hand, name: &str) -> Result<usize> {
    if let Some(k) = hand.fingers.iter().position(|f| f.name == name) {
        return Ok(k);
    }
    match name.parse::<usize>() {
        Ok(k) if k < hand.fingers.len() => Ok(k),
        _ => bail!(
            "--finger-set: the hand {} has no finger {name:?} (fingers: {})",
            hand.name,
            hand.fingers
                .iter()
                .map(|f| f.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
