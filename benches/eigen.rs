//! Benchmark of the eigen module on a synthetic 3D frame model resembling the Enterprise
//! wheel: an annular lattice of steel tubes (3D Euler-Bernoulli beams, 6 DOF per node,
//! consistent mass), clamped at the inner ring ("hub fixed").
//!
//! Run: `cargo bench --bench eigen` (release). Prints the time of each stage, the lowest 20
//! frequencies and the solver's work counters. With `EIGEN_BENCH_EXPORT=<dir>` it also writes
//! the stiffness and mass matrices in MatrixMarket format for an independent check (scipy).
//!
//! Synthetic model parameters: 140 angular stations, 11 radial stations from 2.0 m to 7.3 m
//! (the inner one clamped), 2 layers 0.8 m apart; radial, circumferential and layer-to-layer
//! beams plus one diagonal per cell in each layer; rectangular hollow section 80 x 40 x 4 mm;
//! E = 210 GPa, nu = 0.3, rho = 7850 kg/m^3. 2,800 free nodes, 16,800 DOF.

use std::time::Instant;

use enterprise_modal::eigen::{
    LanczosOptions, ShiftInvertSolver, SymmetricFactor, shift_invert_lanczos, union_pattern,
};
use faer::sparse::{SparseColMat, Triplet};

const E: f64 = 210e9;
const NU: f64 = 0.3;
const RHO: f64 = 7850.0;

/// Rectangular hollow section b x h x t (m): area, Iy, Iz, torsion constant J (thin-walled
/// closed section, Bredt), polar moment Ip = Iy + Iz.
struct Section {
    a: f64,
    iy: f64,
    iz: f64,
    j: f64,
    ip: f64,
}

fn rhs(b: f64, h: f64, t: f64) -> Section {
    let a = b * h - (b - 2.0 * t) * (h - 2.0 * t);
    let iy = (b * h.powi(3) - (b - 2.0 * t) * (h - 2.0 * t).powi(3)) / 12.0;
    let iz = (h * b.powi(3) - (h - 2.0 * t) * (b - 2.0 * t).powi(3)) / 12.0;
    let (bm, hm) = (b - t, h - t);
    let j = 2.0 * t * bm * bm * hm * hm / (bm + hm);
    Section {
        a,
        iy,
        iz,
        j,
        ip: iy + iz,
    }
}

/// Local 12 x 12 stiffness and consistent mass of a 3D Euler-Bernoulli beam (Przemieniecki,
/// *Theory of Matrix Structural Analysis*, 1968), DOF order u, v, w, rx, ry, rz per node.
fn beam_local(s: &Section, l: f64) -> ([[f64; 12]; 12], [[f64; 12]; 12]) {
    let g = E / (2.0 * (1.0 + NU));
    let mut k = [[0.0; 12]; 12];
    let mut set = |i: usize, j: usize, v: f64| {
        k[i][j] = v;
        k[j][i] = v;
    };
    let ea = E * s.a / l;
    let gj = g * s.j / l;
    set(0, 0, ea);
    set(6, 6, ea);
    set(0, 6, -ea);
    set(3, 3, gj);
    set(9, 9, gj);
    set(3, 9, -gj);
    // Bending in the x-y plane (v, rz) with Iz.
    let (a, b, c, d) = (
        12.0 * E * s.iz / l.powi(3),
        6.0 * E * s.iz / l.powi(2),
        4.0 * E * s.iz / l,
        2.0 * E * s.iz / l,
    );
    set(1, 1, a);
    set(7, 7, a);
    set(1, 7, -a);
    set(1, 5, b);
    set(1, 11, b);
    set(5, 7, -b);
    set(7, 11, -b);
    set(5, 5, c);
    set(11, 11, c);
    set(5, 11, d);
    // Bending in the x-z plane (w, ry) with Iy.
    let (a, b, c, d) = (
        12.0 * E * s.iy / l.powi(3),
        6.0 * E * s.iy / l.powi(2),
        4.0 * E * s.iy / l,
        2.0 * E * s.iy / l,
    );
    set(2, 2, a);
    set(8, 8, a);
    set(2, 8, -a);
    set(2, 4, -b);
    set(2, 10, -b);
    set(4, 8, b);
    set(8, 10, b);
    set(4, 4, c);
    set(10, 10, c);
    set(4, 10, d);

    let mut m = [[0.0; 12]; 12];
    let mut setm = |i: usize, j: usize, v: f64| {
        m[i][j] = v;
        m[j][i] = v;
    };
    let mu = RHO * s.a * l;
    setm(0, 0, mu / 3.0);
    setm(6, 6, mu / 3.0);
    setm(0, 6, mu / 6.0);
    let rot = RHO * s.ip * l;
    setm(3, 3, rot / 3.0);
    setm(9, 9, rot / 3.0);
    setm(3, 9, rot / 6.0);
    let f = mu / 420.0;
    for (v, r, sign) in [(1usize, 5usize, 1.0), (2, 4, -1.0)] {
        let (v2, r2) = (v + 6, r + 6);
        setm(v, v, 156.0 * f);
        setm(v2, v2, 156.0 * f);
        setm(v, v2, 54.0 * f);
        setm(v, r, sign * 22.0 * l * f);
        setm(v2, r2, -sign * 22.0 * l * f);
        setm(v, r2, -sign * 13.0 * l * f);
        setm(v2, r, sign * 13.0 * l * f);
        setm(r, r, 4.0 * l * l * f);
        setm(r2, r2, 4.0 * l * l * f);
        setm(r, r2, -3.0 * l * l * f);
    }
    (k, m)
}

/// `T^T A T` for the block-diagonal rotation `T = diag(R, R, R, R)`, rows of `R` = local axes.
fn rotate(a: &[[f64; 12]; 12], r: &[[f64; 3]; 3]) -> [[f64; 12]; 12] {
    let mut t = [[0.0; 12]; 12];
    for blk in 0..4 {
        for i in 0..3 {
            for j in 0..3 {
                t[3 * blk + i][3 * blk + j] = r[i][j];
            }
        }
    }
    let mut at = [[0.0; 12]; 12];
    for i in 0..12 {
        for j in 0..12 {
            at[i][j] = (0..12).map(|k| a[i][k] * t[k][j]).sum();
        }
    }
    let mut out = [[0.0; 12]; 12];
    for i in 0..12 {
        for j in 0..12 {
            out[i][j] = (0..12).map(|k| t[k][i] * at[k][j]).sum();
        }
    }
    out
}

fn local_axes(p: [f64; 3], q: [f64; 3]) -> ([[f64; 3]; 3], f64) {
    let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let x = [d[0] / l, d[1] / l, d[2] / l];
    let reference = if x[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let y0 = cross(reference, x);
    let ny = (y0[0] * y0[0] + y0[1] * y0[1] + y0[2] * y0[2]).sqrt();
    let y = [y0[0] / ny, y0[1] / ny, y0[2] / ny];
    let z = cross(x, y);
    ([x, y, z], l)
}

/// A frame of beams: node coordinates (m), members (node, node, section index), clamped
/// nodes (all six DOFs eliminated) and lumped translational point masses (node, kg).
struct Frame {
    nodes: Vec<[f64; 3]>,
    members: Vec<(usize, usize, usize)>,
    sections: Vec<Section>,
    clamped: Vec<bool>,
    point_masses: Vec<(usize, f64)>,
}

impl Frame {
    /// Assembled stiffness and consistent mass on the free DOFs (both triangles stored).
    fn assemble(&self) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let mut dof_of_node = vec![usize::MAX; self.nodes.len()];
        let mut next = 0;
        for (nd, dof) in dof_of_node.iter_mut().enumerate() {
            if !self.clamped[nd] {
                *dof = next;
                next += 6;
            }
        }
        let n = next;
        let mut tk = Vec::new();
        let mut tm = Vec::new();
        for &(a, b, sec) in &self.members {
            let (axes, l) = local_axes(self.nodes[a], self.nodes[b]);
            let (kl, ml) = beam_local(&self.sections[sec], l);
            let kg = rotate(&kl, &axes);
            let mg = rotate(&ml, &axes);
            let dofs: Vec<Option<usize>> = [a, b]
                .iter()
                .flat_map(|&nd| {
                    let base = dof_of_node[nd];
                    (0..6).map(move |c| (base != usize::MAX).then_some(base + c))
                })
                .collect();
            for i in 0..12 {
                for j in 0..12 {
                    if let (Some(di), Some(dj)) = (dofs[i], dofs[j]) {
                        tk.push(Triplet::new(di, dj, kg[i][j]));
                        tm.push(Triplet::new(di, dj, mg[i][j]));
                    }
                }
            }
        }
        for &(nd, mass) in &self.point_masses {
            let base = dof_of_node[nd];
            if base != usize::MAX {
                for c in 0..3 {
                    tm.push(Triplet::new(base + c, base + c, mass));
                }
            }
        }
        // Symmetrise exactly (the rotation is symmetric only to rounding).
        let k = SparseColMat::try_new_from_triplets(n, n, &tk).unwrap();
        let m = SparseColMat::try_new_from_triplets(n, n, &tm).unwrap();
        (symmetrise(&k), symmetrise(&m))
    }
}

/// Annular lattice (the denser of the two models): 140 angular x 11 radial stations from
/// 2.0 m to 7.3 m (inner ring clamped), 2 layers 0.8 m apart, radial, circumferential and
/// layer-to-layer beams plus one diagonal per cell in each layer; RHS 80 x 40 x 4 mm.
/// 2,800 free nodes, 16,800 DOF.
fn annular_lattice() -> Frame {
    let (n_theta, n_r) = (140, 11);
    let (r0, r1, depth) = (2.0, 7.3, 0.8);
    let node = |it: usize, ir: usize, layer: usize| (layer * n_r + ir) * n_theta + it % n_theta;
    let mut nodes = vec![[0.0; 3]; 2 * n_r * n_theta];
    let mut clamped = vec![false; nodes.len()];
    let mut members = Vec::new();
    for layer in 0..2 {
        for ir in 0..n_r {
            for it in 0..n_theta {
                let th = 2.0 * std::f64::consts::PI * it as f64 / n_theta as f64;
                let r = r0 + (r1 - r0) * ir as f64 / (n_r - 1) as f64;
                let z = if layer == 0 {
                    -depth / 2.0
                } else {
                    depth / 2.0
                };
                nodes[node(it, ir, layer)] = [r * th.cos(), r * th.sin(), z];
                clamped[node(it, ir, layer)] = ir == 0;
                let here = node(it, ir, layer);
                members.push((here, node(it + 1, ir, layer), 0));
                if ir + 1 < n_r {
                    members.push((here, node(it, ir + 1, layer), 0));
                    members.push((here, node(it + 1, ir + 1, layer), 0));
                }
                if layer == 0 {
                    members.push((here, node(it, ir, 1), 0));
                }
            }
        }
    }
    Frame {
        nodes,
        members,
        sections: vec![rhs(0.080, 0.040, 0.004)],
        clamped,
        point_masses: Vec::new(),
    }
}

/// Twenty-boom wheel resembling the Enterprise frame (closer to the target model): 20 radial
/// booms, each two chords 0.7 m apart axially with 69 stations from r = 1.0 m (clamped, the
/// hub) to 7.3 m, chords RHS 80 x 40 x 4 mm, verticals 40 x 40 x 2.9 mm and diagonals
/// 50 x 30 x 2.9 mm at every station; ring beams (50 x 30 x 2.9 mm) between neighbouring
/// booms at every 6th station on both chords; 97 kg on each tip node (half a 194 kg gondola
/// per chord). 2,720 free nodes, 16,320 DOF.
fn boom_wheel() -> Frame {
    let (booms, stations) = (20, 69);
    let (r0, r1, half_depth) = (1.0, 7.3, 0.35);
    let node = |boom: usize, chord: usize, st: usize| ((boom % booms) * 2 + chord) * stations + st;
    let mut nodes = vec![[0.0; 3]; booms * 2 * stations];
    let mut clamped = vec![false; nodes.len()];
    let mut members = Vec::new();
    let mut point_masses = Vec::new();
    for boom in 0..booms {
        let th = 2.0 * std::f64::consts::PI * boom as f64 / booms as f64;
        for chord in 0..2 {
            for st in 0..stations {
                let r = r0 + (r1 - r0) * st as f64 / (stations - 1) as f64;
                let z = if chord == 0 { -half_depth } else { half_depth };
                let nd = node(boom, chord, st);
                nodes[nd] = [r * th.cos(), r * th.sin(), z];
                clamped[nd] = st == 0;
                if st + 1 < stations {
                    members.push((nd, node(boom, chord, st + 1), 0));
                }
                if st % 6 == 0 && st > 0 {
                    members.push((nd, node(boom + 1, chord, st), 2));
                }
            }
            point_masses.push((node(boom, chord, stations - 1), 97.0));
        }
        for st in 1..stations {
            members.push((node(boom, 0, st), node(boom, 1, st), 1));
            if st + 1 < stations {
                members.push((node(boom, 0, st), node(boom, 1, st + 1), 2));
            }
        }
    }
    Frame {
        nodes,
        members,
        sections: vec![
            rhs(0.080, 0.040, 0.004),
            rhs(0.040, 0.040, 0.0029),
            rhs(0.050, 0.030, 0.0029),
        ],
        clamped,
        point_masses,
    }
}

fn symmetrise(a: &SparseColMat<usize, f64>) -> SparseColMat<usize, f64> {
    let mut t = Vec::new();
    for e in a.triplet_iter() {
        t.push(Triplet::new(e.row, e.col, 0.5 * e.val));
        t.push(Triplet::new(e.col, e.row, 0.5 * e.val));
    }
    SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &t).unwrap()
}

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// CPU time of the calling thread in seconds (Linux `CLOCK_THREAD_CPUTIME_ID`). The machine
/// is shared, so CPU time is the figure to compare; wall time is printed alongside.
fn thread_cpu_time() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one Timespec through a valid pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Timing of a stage: best CPU time and best wall time over the repetitions.
#[derive(Clone, Copy)]
struct Timing {
    cpu: f64,
    wall: f64,
}

impl std::fmt::Display for Timing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.4} s CPU ({:.4} s wall)", self.cpu, self.wall)
    }
}

fn best_of<T>(reps: usize, mut f: impl FnMut() -> T) -> (Timing, T) {
    let mut best = Timing {
        cpu: f64::INFINITY,
        wall: f64::INFINITY,
    };
    let mut out = None;
    for _ in 0..reps {
        let t = Instant::now();
        let c = thread_cpu_time();
        let v = f();
        best.cpu = best.cpu.min(thread_cpu_time() - c);
        best.wall = best.wall.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.unwrap())
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let sweep = std::env::var("EIGEN_BENCH_SWEEP").is_ok();
    for (name, frame) in [
        ("20-boom wheel", boom_wheel as fn() -> Frame),
        ("annular lattice", annular_lattice as fn() -> Frame),
    ] {
        if let Ok(only) = std::env::var("EIGEN_BENCH_MODEL")
            && !name.contains(only.as_str())
        {
            continue;
        }
        println!();
        println!("== {name} (synthetic, hub clamped; best of several runs) ==");
        run(name, frame, sweep);
    }
}

fn run(name: &str, frame: fn() -> Frame, sweep: bool) {
    let (t_build, (k, m)) = best_of(3, || frame().assemble());
    let n = k.nrows();
    println!(
        "model: {n} DOF, nnz(K) = {}, nnz(M) = {}; build {}",
        k.compute_nnz(),
        m.compute_nnz(),
        t_build
    );
    if let Ok(dir) = std::env::var("EIGEN_BENCH_EXPORT") {
        use enterprise_modal::report::matrix_market::{Symmetry, write_sparse};
        let dir = std::path::PathBuf::from(dir);
        let tag = name.replace(' ', "_");
        let comment = format!("synthetic {name} (benches/eigen.rs), SI units");
        let (kp, mp) = (
            dir.join(format!("{tag}_k.mtx")),
            dir.join(format!("{tag}_m.mtx")),
        );
        write_sparse(&kp, k.as_ref(), Symmetry::Symmetric, &comment).unwrap();
        write_sparse(&mp, m.as_ref(), Symmetry::Symmetric, &comment).unwrap();
        println!("exported {} and {}", kp.display(), mp.display());
    }

    if let Some(reps) = std::env::var("EIGEN_BENCH_SOLVES")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        // Profiling mode: only repeated solves with the reused plan (for `perf stat`).
        let options = LanczosOptions::lowest(20).unwrap();
        let mut solver = ShiftInvertSolver::for_pencil(k.as_ref(), m.as_ref()).unwrap();
        let (t, _) = best_of(reps, || {
            solver.solve(k.as_ref(), m.as_ref(), &options).unwrap()
        });
        println!("{reps} solves, best {t}");
        return;
    }
    let (t_pattern, pattern) = best_of(3, || union_pattern(k.as_ref(), m.as_ref()).unwrap());
    let (t_symbolic, mut factor) =
        best_of(3, || SymmetricFactor::new(pattern.as_ref(), 16).unwrap());
    println!(
        "pattern union {}; symbolic analysis (AMD + structure) {}; nnz(L) = {}, \
         supernodal = {}",
        t_pattern,
        t_symbolic,
        factor.factor_len(),
        factor.is_supernodal()
    );
    let (t_numeric, info) = best_of(5, || {
        factor
            .factorize(k.as_ref(), Some(m.as_ref()), -1.0)
            .unwrap()
    });
    println!(
        "numeric LDL^T of K - sigma M (symbolic reused): {} (max pivot ratio {:.1e})",
        t_numeric, info.max_pivot_ratio
    );
    let mut block = faer::Mat::<f64>::from_fn(n, 4, |i, j| ((i * 7 + j * 3) % 11) as f64);
    let (t_solve, ()) = best_of(5, || factor.solve_in_place(block.as_mut()).unwrap());
    println!("block solve (4 right-hand sides): {t_solve}");

    let options = LanczosOptions::lowest(20).unwrap();
    let (t_once, modes) = best_of(3, || {
        shift_invert_lanczos(k.as_ref(), m.as_ref(), &options).unwrap()
    });
    println!(
        "shift_invert_lanczos, 20 modes, plan + factorise + iterate + Sturm check: {}",
        t_once
    );
    let mut solver = ShiftInvertSolver::for_pencil(k.as_ref(), m.as_ref()).unwrap();
    let (t_reuse, modes2) = best_of(3, || {
        solver.solve(k.as_ref(), m.as_ref(), &options).unwrap()
    });
    println!("ShiftInvertSolver::solve (symbolic reused): {t_reuse}");
    let no_sturm = options.clone().with_sturm_check(false);
    let (t_nosturm, _) = best_of(3, || {
        solver.solve(k.as_ref(), m.as_ref(), &no_sturm).unwrap()
    });
    println!("  the same without the Sturm check: {t_nosturm}");
    println!("stats: {:?}", modes.stats);
    println!("sturm: {:?}", modes.sturm);
    println!("max backward error: {:.2e}", modes.max_residual());
    let f = modes.frequencies_hz();
    println!("frequencies (Hz):");
    for (j, fj) in f.iter().enumerate() {
        println!(
            "  {:2}  {:.6}  residual {:.1e}",
            j + 1,
            fj,
            modes.residuals[j]
        );
    }
    let agree = modes
        .eigenvalues
        .iter()
        .zip(&modes2.eigenvalues)
        .map(|(a, b)| ((a - b) / a).abs())
        .fold(0.0, f64::max);
    println!("reused-plan result agrees to {agree:.1e} (relative)");

    if sweep {
        println!("sweep: block size x basis size (reused plan, no Sturm check)");
        for block in [3, 4, 6, 8] {
            for basis in [48, 64, 80, 100, 128] {
                let o = LanczosOptions::lowest(20)
                    .unwrap()
                    .with_block_size(block)
                    .unwrap()
                    .with_basis_size(basis)
                    .unwrap()
                    .with_sturm_check(false);
                let (t, r) = best_of(2, || solver.solve(k.as_ref(), m.as_ref(), &o).unwrap());
                println!(
                    "  block {block:2} basis {basis:3}: {t}  steps {:3} restarts {:2} solves {:4}",
                    r.stats.block_steps, r.stats.restarts, r.stats.solves
                );
            }
        }
    }
}
