//! `pvgrasp hand [--hand HAND.toml]`: the hand as JSON on stdout (fingers, joints with limits,
//! fingertip radius, each finger's sampled workspace in the palm frame).

use anyhow::Result;
use pvgrasp::hand::{describe, Hand};
use std::path::PathBuf;

/// Which hand: the built-in one, or a `hand.toml` with its URDF.
#[derive(clap::Args, Clone, Debug)]
pub struct HandArgs {
    /// `default` (the built-in 16-joint pvhand) or a HAND.toml naming a URDF file.
    #[arg(long, default_value = "default")]
    pub hand: String,
}

impl HandArgs {
    pub fn load(&self) -> Result<Hand> {
        Ok(match self.hand.as_str() {
            "default" => Hand::builtin(),
            path => Hand::load(&PathBuf::from(path))?,
        })
    }
}

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub hand: HandArgs,
    /// Fingertip positions sampled per finger for its workspace box.
    #[arg(long, default_value_t = 4096)]
    pub samples: usize,
}

pub fn run(args: Args) -> Result<()> {
    let hand = args.hand.load()?;
    let text = serde_json::to_string_pretty(&describe(&hand, args.samples))?;
    println!("{text}");
    Ok(())
}
