//! Options shared by the commands that reconstruct and plan: the membrane's integrator and
//! attraction, the hand's fingers and the planner's gains (flags, or `--config FILE.toml`).

use anyhow::{bail, Context, Result};
use pvgrasp::grasp::GraspOptions;
use pvgrasp::hand::Hand;
use pvgrasp::membrane::Integrator;
use pvgrasp::planner::Gains;
use pvgrasp::reconstruction::ReconstructionOptions;
use serde::Deserialize;
use std::path::PathBuf;

/// How the membrane evolves (§IV).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MembraneIntegrator {
    /// Projected over-relaxation to the membrane's equilibrium (default; tens of sweeps).
    Relaxation,
    /// The paper's explicit Euler with the decaying repulsion (thousands of steps).
    Euler,
}

/// The reconstruction's options.
#[derive(clap::Args, Clone, Debug)]
pub struct ReconstructionArgs {
    /// How the membrane evolves.
    #[arg(long, value_enum, default_value = "relaxation")]
    pub membrane: MembraneIntegrator,
    /// Beyond the paper: pull the membrane into the concavities of the visual hull with this
    /// force (N, e.g. 0.01; relaxation only). 0 is the paper's membrane.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative)]
    pub attraction: f64,
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a finite number ≥ 0")),
    }
}

impl ReconstructionArgs {
    pub fn options(&self) -> ReconstructionOptions {
        let mut opts = ReconstructionOptions::default();
        opts.membrane.integrator = match self.membrane {
            MembraneIntegrator::Relaxation => Integrator::Relaxation,
            MembraneIntegrator::Euler => Integrator::Euler,
        };
        opts.membrane.attraction = self.attraction;
        opts
    }
}

/// The grasp planner's options.
#[derive(clap::Args, Clone, Debug)]
pub struct PlanningArgs {
    /// How many fingers grasp (the hand's first N, unless --finger-set names them).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=6))]
    pub fingers: u8,
    /// The fingers that grasp, by name or index, in order round the approach (e.g. f0,f1,f2).
    #[arg(long, value_delimiter = ',')]
    pub finger_set: Option<Vec<String>>,
    /// k_cm, the pull of the grasp plane toward the centre of mass (§V-B; 0 lets it go).
    #[arg(long, value_parser = non_negative)]
    pub k_cm: Option<f64>,
    /// A TOML file with a [gains] table (k_plane, k_equilateral, k_area, k_cm, k_orientation,
    /// epsilon_f) and optionally `fingers = [...]`; flags override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// `--config FILE.toml`.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    #[serde(default)]
    gains: Option<Gains>,
    fingers: Option<Vec<String>>,
}

impl PlanningArgs {
    /// The grasp options for `hand`, with `reconstruction`.
    pub fn options(
        &self,
        hand: &Hand,
        reconstruction: ReconstructionOptions,
    ) -> Result<GraspOptions> {
        let config: ConfigFile = match &self.config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("{}: cannot read", path.display()))?;
                toml::from_str(&text).map_err(|e| {
                    anyhow::anyhow!("{}: {}", path.display(), e.message().replace('\n', " "))
                })?
            }
            None => ConfigFile::default(),
        };
        let mut opts = GraspOptions::with_fingers(self.fingers as usize);
        opts.reconstruction = reconstruction;
        if let Some(g) = config.gains {
            opts.planner.gains = g;
        }
        if let Some(k) = self.k_cm {
            opts.planner.gains.k_cm = k;
        }
        let g = &opts.planner.gains;
        let all = [
            g.k_plane,
            g.k_equilateral,
            g.k_area,
            g.k_cm,
            g.k_orientation,
            g.epsilon_f,
        ];
        if all.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            bail!("the planner's gains must be finite and ≥ 0 (got {g:?})");
        }
        if let Some(names) = self.finger_set.as_ref().or(config.fingers.as_ref()) {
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
