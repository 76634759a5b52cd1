//! GP prediction and learning for an instruction count (issue 19): the benchmarks' model
//! (`benches/gp_model.rs`: n = 50, D = 7, f64, capacity 64), `CALLS` calls of one operation:
//! `mean`, `mean_and_variance` (latent), or `slide` (append a point, remove the oldest:
//! the learning window's step at n = 50).
//!
//! ```bash
//! cargo build --release -p uam-core --example gp_instructions
//! valgrind --tool=callgrind target/release/examples/gp_instructions mean 0      # set-up only
//! valgrind --tool=callgrind target/release/examples/gp_instructions mean 10000
//! ```
//! The difference of the two totals over 10 000 is one call's instruction count.

#[path = "../../../benches/common.rs"]
mod common;
#[path = "../../../benches/gp_model.rs"]
mod gp_model;

use common::uniform;
use gp_model::{D, model};
use nalgebra::SVector;
use std::hint::black_box;
use uam_core::gp::VarianceKind;

fn main() {
    let mut args = std::env::args().skip(1);
    let operation = args.next().unwrap_or_else(|| "mean".to_owned());
    let calls: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let (mut gp, q) = model::<f64, 64>();
    let mut s = 11u64;
    // The slide's points, drawn before the count starts whatever `calls`.
    let points: Vec<(SVector<f64, D>, f64)> = (0..1024)
        .map(|_| {
            (
                SVector::from_fn(|_, _| uniform(&mut s)),
                0.5 * uniform(&mut s),
            )
        })
        .collect();
    let mut total = 0.0;
    for k in 0..calls {
        total += match operation.as_str() {
            "mean" => black_box(&gp).mean(black_box(&q)),
            "mean_and_variance" => {
                black_box(&gp)
                    .mean_and_variance(black_box(&q), VarianceKind::Latent)
                    .1
            }
            "slide" => {
                let (x, y) = &points[k % points.len()];
                match black_box(&mut gp).slide(black_box(x), *y, 0) {
                    Ok(()) => 0.0,
                    Err(e) => panic!("slide: {e}"),
                }
            }
            other => panic!("unknown operation {other:?}: mean, mean_and_variance or slide"),
        };
    }
    println!("{total}");
}
