//! `slicekit`: the command-line front end of slicekit-core.
//!
//! Conventions shared by every subcommand: the output format follows the
//! `-o` file's extension; `--json` prints machine-readable results on stdout;
//! exit code 0 on success, 2 on a usage error (clap), 1 on an input or
//! processing error with a single `error: …` line on stderr; output files are
//! written atomically, so an error leaves none behind. Output to a closed
//! pipe (`slicekit … --json | head`) ends the process quietly.

/// `println!` for the subcommands' stdout: a closed pipe ends the process
/// quietly (exit 0) instead of the panic a plain `println!` gives, Rust
/// ignoring SIGPIPE; any other write error is an `error:` line and exit 1.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::stdout_line(format_args!($($t)*))
    };
}

/// The body of [`outln!`].
pub fn stdout_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|_| out.write_all(b"\n")) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

mod bench;
mod bench_msp;
mod bench_seg;
mod bench_simplify;
mod bench_skeleton;
mod demo;
mod info;
mod input;
mod msp_cmd;
mod output;
mod peers;
mod render;
mod seg_cmd;
mod simplify_cmd;
mod skeleton_cmd;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

pub type CliResult<T = ()> = Result<T, Box<dyn std::error::Error>>;

#[derive(Parser)]
#[command(
    name = "slicekit",
    version,
    about = "Slice-driven shape analysis: MSP, segmentation, skeletons, simplification"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Counts, topology and repairs of a mesh file, as JSON.
    Info(info::InfoArgs),
    /// Convert a mesh between OBJ, PLY, OFF and STL (format from the extension).
    Convert(info::ConvertArgs),
    /// Minimum slice perimeter per vertex (thesis Ch. 3).
    Msp(msp_cmd::MspArgs),
    /// Shape Diameter Function per vertex (Shapira et al. 2008), for comparison.
    Sdf(msp_cmd::SdfArgs),
    /// Hierarchical part segmentation from the MSP (thesis Ch. 4).
    Segment(seg_cmd::SegmentArgs),
    /// Benchmark metrics (Chen et al. 2009) of a segmentation against human ones.
    EvalSeg(seg_cmd::EvalArgs),
    /// Curve skeleton by greedy edge-swap degeneration (thesis Ch. 5).
    Skeleton(skeleton_cmd::SkeletonArgs),
    /// User-controllable simplification: QEM progressive mesh, weights, refinement (thesis Ch. 6).
    Simplify(simplify_cmd::SimplifyArgs),
    /// A PNG preview of a mesh with its colours (e.g. an `msp -o x.ply` output).
    Render(render::RenderArgs),
    /// Run everything on the bundled triceratops (CC0, from CGAL's data).
    Demo(demo::DemoArgs),
    /// Benchmarks: our numbers and the peers' from the same run.
    Bench(bench::BenchArgs),
}

/// Every option that takes a value, in every subcommand, reads a leading
/// minus as a negative number: `--salience -1` reaches the validation, which
/// refuses it by name, instead of failing as an unknown flag `-1`.
fn with_negative_values(c: clap::Command) -> clap::Command {
    c.mut_args(|a| {
        let takes = a.get_action().takes_values();
        a.allow_negative_numbers(takes)
    })
    .mut_subcommands(with_negative_values)
}

fn main() -> ExitCode {
    let mut command = with_negative_values(Cli::command());
    let cli = command
        .try_get_matches_from_mut(std::env::args_os())
        .and_then(|m| Cli::from_arg_matches(&m))
        .unwrap_or_else(|e| e.format(&mut command).exit());
    let result = match cli.command {
        Command::Info(a) => info::run(a),
        Command::Convert(a) => info::convert(a),
        Command::Msp(a) => msp_cmd::run(a),
        Command::Sdf(a) => msp_cmd::run_sdf(a),
        Command::EvalSeg(a) => seg_cmd::eval(a),
        Command::Segment(a) => seg_cmd::run_segment(a),
        Command::Simplify(a) => simplify_cmd::run(a),
        Command::Skeleton(a) => skeleton_cmd::run(a),
        Command::Render(a) => render::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let msg = e.to_string();
            // One line, with the repair when there is one.
            let hint = if msg.contains("not manifold") {
                " (`--split-non-manifold` — on msp, sdf, segment, skeleton and convert — gives sheets that touch their own vertices)"
            } else if msg.contains("the mesh is open") {
                " (`slicekit skeleton --fill-holes N`, or `convert --fill-holes N`, closes boundary loops of at most N edges; `convert --weld` zips open seams)"
            } else {
                ""
            };
            eprintln!("error: {msg}{hint}");
            ExitCode::from(1)
        }
    }
}
