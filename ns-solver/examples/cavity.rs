//! Lid-driven cavity to steady state, compared with Ghia et al. (1982) and, at Re = 1000, with
//! Botella & Peyret (1998).
//!
//! `cargo run --release -p ns-solver --example cavity -- --re 1000 --n 256 [--cfl 0.4]
//!  [--rate 1e-5] [--tmax 200] [--vtk out.vtk]`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |name: &str, default: f64| -> f64 {
        args.iter()
            .position(|a| a == name)
            .and_then(|k| args.get(k + 1))
            .map(|v| v.parse().unwrap_or_else(|e| panic!("{name} {v}: {e}")))
            .unwrap_or(default)
    };
    let re = get("--re", 100.0);
    let n = get("--n", 128.0) as usize;
    let cfl = get("--cfl", 0.4);
    let rate = get("--rate", 1e-5);
    let tmax = get("--tmax", 300.0);
    let dt = cfl / n as f64;
    let mut s = common::cavity(n, re, dt);
    println!(
        "cavity Re={re} n={n} dt={dt} steady when max|du/dt| < {rate}; pressure levels {}",
        s.pressure_levels()
    );
    let t0 = Instant::now();
    let ghia_u = format!("ghia1982/ghia1982_Re{re}_u_vertical_centerline.csv");
    let ghia_v = format!("ghia1982/ghia1982_Re{re}_v_horizontal_centerline.csv");
    let has_ghia = common::reference_path(&ghia_u).exists();
    let (gu, gv) = if has_ghia {
        (
            common::read_columns(&ghia_u, &["y_exact", "u"]),
            common::read_columns(&ghia_v, &["x_exact", "v"]),
        )
    } else {
        (vec![vec![]; 2], vec![vec![]; 2])
    };
    let mut r = f64::INFINITY;
    let mut iters = [0usize; 3];
    let mut nsteps = 0u64;
    while s.time() < tmax && r >= rate {
        let t_next = s.time() + 1.0;
        r = common::run_to_steady(&mut s, rate, 1.0, t_next);
        let st = s.last_solve_stats();
        for k in 0..3 {
            iters[k] = st[k].iterations;
        }
        nsteps = s.steps();
        if has_ghia {
            let (eu, ev) = common::centreline_errors(&s, &gu[0], &gu[1], &gv[0], &gv[1]);
            println!(
                "t={:8.2} steps={nsteps:7} rate={r:.2e} ghia max|du|={eu:.4} max|dv|={ev:.4} iters(u,v,p)={iters:?} div={:.1e} wall={:.1}s",
                s.time(),
                s.max_divergence(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    println!("steady (rate {r:.2e}) at t={:.2} after {nsteps} steps, wall {wall:.1} s, {:.3} ms/step, {:.1} ns/cell/step", s.time(), 1e3 * wall / nsteps as f64, 1e9 * wall / (nsteps as f64 * s.cells() as f64));
    let [te, th, tp] = s.timings();
    let tt = (te + th + tp).max(1e-12);
    println!(
        "time split: explicit {:.0}%, Helmholtz {:.0}%, projection (Poisson) {:.0}%; Poisson {:.3} ms/step",
        100.0 * te / tt,
        100.0 * th / tt,
        100.0 * tp / tt,
        1e3 * tp / nsteps as f64
    );
    if has_ghia {
        let (eu, ev) = common::centreline_errors(&s, &gu[0], &gu[1], &gv[0], &gv[1]);
        println!("Ghia Re={re}: max|du|={eu:.5} max|dv|={ev:.5}");
        if args.iter().any(|a| a == "--table") {
            for (y, u) in gu[0].iter().zip(&gu[1]) {
                println!(
                    "  y={y:.4} u_ref={u:8.5} u={:8.5}",
                    s.velocity_at(0.5, *y)[0]
                );
            }
            for (x, v) in gv[0].iter().zip(&gv[1]) {
                println!(
                    "  x={x:.4} v_ref={v:8.5} v={:8.5}",
                    s.velocity_at(*x, 0.5)[1]
                );
            }
        }
    }
    // Centreline extrema (sampled every 1e-4).
    let (mut umin, mut yu) = (f64::INFINITY, 0.0);
    let (mut vmin, mut xvmin, mut vmax, mut xvmax) = (f64::INFINITY, 0.0, f64::NEG_INFINITY, 0.0);
    for k in 0..=10_000 {
        let a = k as f64 * 1e-4;
        let u = s.velocity_at(0.5, a)[0];
        let v = s.velocity_at(a, 0.5)[1];
        if u < umin {
            (umin, yu) = (u, a);
        }
        if v < vmin {
            (vmin, xvmin) = (v, a);
        }
        if v > vmax {
            (vmax, xvmax) = (v, a);
        }
    }
    println!("extrema: u_min={umin:.5} at y={yu:.4}; v_max={vmax:.5} at x={xvmax:.4}; v_min={vmin:.5} at x={xvmin:.4}");
    if re == 1000.0 {
        let bu = common::read_columns(
            "botella-peyret1998/bp1998_Re1000_vertical_centerline.csv",
            &["y", "u"],
        );
        let bv = common::read_columns(
            "botella-peyret1998/bp1998_Re1000_horizontal_centerline.csv",
            &["x", "v"],
        );
        let (eu, ev) = common::centreline_errors(&s, &bu[0], &bu[1], &bv[0], &bv[1]);
        println!("Botella-Peyret Re=1000: max|du|={eu:.5} max|dv|={ev:.5}");
    }
    if let Some(k) = args.iter().position(|a| a == "--vtk") {
        if let Some(p) = args.get(k + 1) {
            s.write_vtk(std::path::Path::new(p)).expect("write vtk");
            println!("wrote {p}");
        }
    }
}
