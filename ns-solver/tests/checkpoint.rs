//! A solver saved mid-run and restored into a freshly built one continues bit for bit (fields,
//! BDF2 history, the solves' initial guesses, Dirichlet data); a state of another grid is
//! refused.

use ns_solver::{NsConfig, NsSolver, Side, SideKind};

fn cavity(n: usize) -> NsSolver {
    let cfg = NsConfig {
        nx: n,
        ny: n,
        x: [0.0, 1.0],
        y: [0.0, 1.0],
        nu: 0.01,
        dt: 0.01,
        body_force: [0.0, 0.0],
        sides: [
            SideKind::Periodic,
            SideKind::Periodic,
            SideKind::Coupled,
            SideKind::Wall,
        ],
    };
    let mut s = NsSolver::new(cfg).expect("solver");
    s.set_side_uniform(Side::Top, 1.0, 0.0).expect("lid");
    s
}

#[test]
fn restored_solver_continues_bit_for_bit() {
    let mut a = cavity(16);
    a.advance(30).expect("steps");
    // Dirichlet data from points, as the coupler sends them
    let pts: Vec<[f64; 4]> = (0..=8)
        .map(|k| {
            let x = k as f64 / 8.0;
            [x, 0.0, 0.3 * x, 0.02 * (6.0 * x).sin()]
        })
        .collect();
    a.set_side_samples(Side::Bottom, &pts).expect("samples");
    a.advance(3).expect("steps");
    let mut state = Vec::new();
    a.save_state(&mut state).expect("save");
    let mut b = cavity(16);
    b.restore_state(&mut &state[..]).expect("restore");
    // new boundary data after the restore, as at the next exchange
    let pts2: Vec<[f64; 4]> = pts.iter().map(|p| [p[0], p[1], 0.8 * p[2], 0.01]).collect();
    for s in [&mut a, &mut b] {
        s.set_side_samples(Side::Bottom, &pts2).expect("samples");
        s.advance(40).expect("steps");
    }
    assert_eq!(a.steps(), b.steps());
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    for (fa, fb) in a.cell_fields().iter().zip(b.cell_fields().iter()) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(fa), bits(fb));
    }
    for k in 0..=20 {
        let (x, y) = (0.05 * k as f64, 0.3 + 0.02 * k as f64);
        let (p, q) = (a.velocity_at(x, y), b.velocity_at(x, y));
        assert_eq!(
            [p[0].to_bits(), p[1].to_bits()],
            [q[0].to_bits(), q[1].to_bits()]
        );
    }
    let mut c = cavity(8);
    let e = c.restore_state(&mut &state[..]).expect_err("another grid");
    assert!(e.to_string().contains("grid"), "{e}");
}
