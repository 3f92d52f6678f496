//! The VUMAT's speed against the plain C Hooke VUMAT, timed interleaved: round after round,
//! each contender makes a burst of calls on the same 136-point block, so that a slow spell
//! of the machine (a busy neighbour on a virtual machine) falls on all of them alike. The
//! ratio to the C reference is taken within each round; the report gives each contender's
//! fastest and median round and the median ratio. Criterion times one contender after the
//! other, which on a noisy machine can move a ratio by a third.
//!
//! `cargo bench --bench interleaved` (`ROUNDS=n` for more or fewer rounds than 31).

#[path = "shared/mod.rs"]
mod shared;

use breakage::ffi::vumat_;
use shared::{reference_library, vumat_case, NB};
use std::hint::black_box;
use std::time::Instant;

/// One contender: a name, a VUMAT and the block it is called on.
struct Contender {
    name: &'static str,
    f: abaqus_host::VumatFn,
    block: abaqus_host::VumatBlock,
    strain: Vec<f64>,
    calls: usize,
    /// Nanoseconds per call, per round.
    times: Vec<f64>,
}

impl Contender {
    fn burst(&mut self) {
        let t0 = Instant::now();
        for _ in 0..self.calls {
            self.block.strain_inc.copy_from_slice(&self.strain);
            // SAFETY: a VUMAT; the block's arrays have the sizes of its shape.
            unsafe { self.block.call(black_box(self.f)) };
            black_box(&self.block.stress_new);
        }
        self.times
            .push(t0.elapsed().as_secs_f64() * 1e9 / self.calls as f64);
    }
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

fn main() {
    // `cargo bench` passes `--bench`; a filter or other flags are not for this one.
    let rounds: usize = std::env::var("ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(31)
        .max(1);
    let reference = reference_library("benches/c/hooke.c", "hooke_reference");
    // SAFETY: hooke.c's vumat_ has the VUMAT signature; `reference` outlives the calls.
    let hooke: abaqus_host::VumatFn = unsafe { reference.function("vumat_") }.unwrap();
    let ours = vumat_ as abaqus_host::VumatFn;
    let contender = |name, f, crushing, calls| {
        let (block, strain) = vumat_case(crushing);
        Contender {
            name,
            f,
            block,
            strain,
            calls,
            times: Vec::new(),
        }
    };
    let mut all = [
        contender("vumat_ elastic", ours, false, 2000),
        contender("plain C Hooke VUMAT (reference)", hooke, false, 4000),
        contender("vumat_ crushing", ours, true, 200),
    ];
    // Warm-up: a round not counted.
    for c in all.iter_mut() {
        c.burst();
        c.times.clear();
    }
    for _ in 0..rounds {
        for c in all.iter_mut() {
            c.burst();
        }
    }
    println!("{NB}-point f64 blocks, {rounds} interleaved rounds (time per call):");
    println!(
        "{:<34} {:>11} {:>11} {:>14}",
        "contender", "fastest", "median", "points/s (med)"
    );
    for c in &all {
        let med = median(&c.times);
        let min = c.times.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{:<34} {:>8.3} us {:>8.3} us {:>12.2} M",
            c.name,
            min / 1e3,
            med / 1e3,
            NB as f64 / med * 1e3
        );
    }
    let ratios: Vec<f64> = all[0]
        .times
        .iter()
        .zip(&all[1].times)
        .map(|(a, b)| a / b)
        .collect();
    let (lo, hi) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    println!(
        "elastic vumat_ / plain C Hooke, per round: median {:.2}x (range {lo:.2}-{hi:.2}x)",
        median(&ratios)
    );
    // Sanity: the crushing block crushes, the elastic one does not.
    let b0 = all[0].block.state_old[0];
    assert!(all[0].block.state_new[..NB].iter().all(|&b| b == b0));
    assert!(all[2].block.state_new[..NB].iter().all(|&b| b > b0));
}
