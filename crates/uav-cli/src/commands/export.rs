//! `uav export`: a run's policy as C99, a no_std Rust module or an ONNX model.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A run directory of `uav train` (policy.safetensors and policy.json), or an ftc
    /// directory (lon/ and lat/).
    #[arg(value_name = "RUN_DIR")]
    run: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    format: ExportFormatArg,
    /// The directory to write into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ExportFormatArg {
    /// NAME.h, NAME.c and NAME_test.c (C99, no libm, no heap).
    C,
    /// NAME.rs (no_std, no alloc) and NAME_test.rs.
    Rust,
    /// NAME.onnx (opset 13).
    Onnx,
}

pub fn run(args: ExportArgs) -> ExitCode {
    use uav_rl::export::{ExportFormat, export_run};
    let format = match args.format {
        ExportFormatArg::C => ExportFormat::C,
        ExportFormatArg::Rust => ExportFormat::Rust,
        ExportFormatArg::Onnx => ExportFormat::Onnx,
    };
    match export_run(&args.run, format, &args.out) {
        Ok(report) => {
            for p in &report.policies {
                println!(
                    "{}: {} ({} -> {}, {} parameters; max |exported - host| {:.3e})",
                    p.name,
                    p.source.display(),
                    p.obs_dim,
                    p.action_dim,
                    p.parameters,
                    p.max_deviation
                );
                for f in &p.files {
                    println!("  {}", f.display());
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            // Anything wrong with the input (a missing, corrupt or unexportable policy) is
            // bad input; failing to write the output is a failure.
            let bad_input = matches!(e, uav_rl::RlError::BadFile { .. } | uav_rl::RlError::InvalidConfig { .. });
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
