//! McCormick envelopes of a bilinear moment term `m = p f` (eq 5.13), written into a
//! [`Program`]: over one box (the coupled planner's P1, section 5.2.2) or over a grid of
//! cells along `p` with one binary a cell (the accurate formulation the text compares
//! with, "[61]": exact as the cells shrink).

use crate::mip::{Program, Sense};

/// An affine expression `Σ aₖ xₖ + c` of a program's variables (a toe's arm).
#[derive(Debug, Clone, Default)]
pub struct Affine {
    pub terms: Vec<(usize, f64)>,
    pub c: f64,
}

impl Affine {
    pub fn value(&self, x: &[f64]) -> f64 {
        self.terms.iter().map(|&(k, a)| a * x[k]).sum::<f64>() + self.c
    }

    /// `self + s · other`.
    pub fn add(&mut self, other: &Affine, s: f64) {
        self.terms.extend(other.terms.iter().map(|&(k, a)| (k, a * s)));
        self.c += s * other.c;
    }

    pub fn var(k: usize) -> Affine {
        Affine { terms: vec![(k, 1.0)], c: 0.0 }
    }
}

/// The four McCormick rows of `m = p f` over `[pl, pu] × [fl, fu]`, each scaled by `on`
/// (a binary: the rows hold at `on = 1` and vanish with `p = f = m = 0` at `on = 0`;
/// `None`: always on):
/// `m ≥ pl f + fl p − pl fl`, `m ≥ pu f + fu p − pu fu`, `m ≤ pu f + fl p − pu fl`,
/// `m ≤ pl f + fu p − pl fu`.
fn rows(prog: &mut Program, name: &str, m: usize, p: &Affine, f: &Affine, [pl, pu]: [f64; 2], [fl, fu]: [f64; 2], on: Option<usize>) {
    for (pp, ff, sense, tag) in [(pl, fl, Sense::Ge, "ll"), (pu, fu, Sense::Ge, "uu"), (pu, fl, Sense::Le, "ul"), (pl, fu, Sense::Le, "lu")] {
        // m − pp f − ff p (sense) −pp ff
        let mut terms = vec![(m, 1.0)];
        terms.extend(f.terms.iter().map(|&(k, v)| (k, -pp * v)));
        terms.extend(p.terms.iter().map(|&(k, v)| (k, -ff * v)));
        let mut rhs = pp * f.c + ff * p.c;
        match on {
            Some(z) => terms.push((z, pp * ff)),
            None => rhs -= pp * ff,
        }
        prog.row(format!("{name}_{tag}"), terms, sense, rhs);
    }
}

/// The range of `p f` over the box.
fn product_range([pl, pu]: [f64; 2], [fl, fu]: [f64; 2]) -> [f64; 2] {
    let c = [pl * fl, pl * fu, pu * fl, pu * fu];
    [c.iter().copied().fold(f64::INFINITY, f64::min), c.iter().copied().fold(f64::NEG_INFINITY, f64::max)]
}

/// A variable `m` in the McCormick envelope of `p f` over `[pl, pu] × [fl, fu]` (the
/// caller keeps `p` and `f` in the box): the tightest convex relaxation of the product
/// there, exact on the box's edges.
pub fn envelope(prog: &mut Program, name: &str, p: &Affine, f: &Affine, pb: [f64; 2], fb: [f64; 2]) -> usize {
    let [lo, hi] = product_range(pb, fb);
    let m = prog.var(name.to_string(), lo, hi);
    rows(prog, name, m, p, f, pb, fb, None);
    m
}

/// `p`'s range `[pl, pu]` cut into equal cells, one binary each (exactly one on), and
/// `p` split into a part per cell, zero unless its cell is on: the grid the piecewise
/// envelopes of every product with `p` share ([`gridded`]).
#[derive(Debug, Clone)]
pub struct Cells {
    /// Per cell: its bounds, its binary and `p`'s part.
    pub cells: Vec<([f64; 2], usize, usize)>,
}

pub fn cells(prog: &mut Program, name: &str, p: &Affine, pb: [f64; 2], count: usize) -> Cells {
    let width = (pb[1] - pb[0]) / count as f64;
    let mut sum = p.clone();
    let mut out = Vec::new();
    for k in 0..count {
        let cb = [pb[0] + width * k as f64, pb[0] + width * (k + 1) as f64];
        let z = prog.binary_var(format!("{name}_z{k}"));
        let pk = prog.var(format!("{name}_p{k}"), cb[0].min(0.0), cb[1].max(0.0));
        within(prog, &format!("{name}_{k}"), pk, z, cb);
        sum.terms.push((pk, -1.0));
        out.push((cb, z, pk));
    }
    prog.row(format!("{name}_sum"), sum.terms, Sense::Eq, -sum.c);
    let on: Vec<usize> = out.iter().map(|c| c.1).collect();
    prog.row(format!("{name}_one"), on.iter().map(|&z| (z, 1.0)).collect(), Sense::Eq, 1.0);
    prog.one_hot.push(on);
    Cells { cells: out }
}

/// `l z ≤ v ≤ u z`.
fn within(prog: &mut Program, name: &str, v: usize, z: usize, [l, u]: [f64; 2]) {
    prog.row(format!("{name}_lo"), vec![(v, 1.0), (z, -l)], Sense::Ge, 0.0);
    prog.row(format!("{name}_hi"), vec![(v, 1.0), (z, -u)], Sense::Le, 0.0);
}

/// A variable `m` for `p f` over `p`'s [`Cells`] and `f ∈ [fl, fu]`: `f` and `m` split
/// into a part per cell, zero unless its cell is on, each part in its cell's McCormick
/// envelope (the disaggregated, convex-hull form of the piecewise envelope). Its error is
/// at most a cell's width times `(fu − fl) / 4`.
pub fn gridded(prog: &mut Program, name: &str, grid: &Cells, f: &Affine, fb: [f64; 2]) -> usize {
    let lo = grid.cells.first().map_or(0.0, |c| c.0[0]);
    let hi = grid.cells.last().map_or(0.0, |c| c.0[1]);
    let [ml, mh] = product_range([lo, hi], fb);
    let m = prog.var(name.to_string(), ml, mh);
    let (mut sum_f, mut sum_m) = (f.clone(), Affine::var(m));
    for (k, &(cb, z, pk)) in grid.cells.iter().enumerate() {
        let [cl, ch] = product_range(cb, fb);
        let fk = prog.var(format!("{name}_f{k}"), fb[0].min(0.0), fb[1].max(0.0));
        let mk = prog.var(format!("{name}_m{k}"), cl.min(0.0), ch.max(0.0));
        within(prog, &format!("{name}_{k}_f"), fk, z, fb);
        rows(prog, &format!("{name}_{k}"), mk, &Affine::var(pk), &Affine::var(fk), cb, fb, Some(z));
        sum_f.terms.push((fk, -1.0));
        sum_m.terms.push((mk, -1.0));
    }
    for (tag, e) in [("f", sum_f), ("m", sum_m)] {
        prog.row(format!("{name}_sum{tag}"), e.terms, Sense::Eq, -e.c);
    }
    m
}

/// The relaxation of the moment `p × f` (eq 5.11) with the moment variables of eq 5.13,
/// `m_ab = p_a f_b` for `a ≠ b`, each in its [`envelope`] over the box `[pb, fb]`
/// (`cells: None`) or [`gridded`] over `cells` cells of each arm axis (one grid an axis,
/// shared by its two products): per axis `(p × f)_a = m_bc − m_cb`, `(a, b, c)` cyclic, as
/// affine expressions of the new variables (named `m{tag}_{a}{b}`, grids `z{tag}_{a}`).
pub fn cross(prog: &mut Program, tag: &str, p: &[Affine; 3], f: &[usize; 3], pb: &[[f64; 3]; 2], fb: &[[f64; 3]; 2], cells: Option<usize>) -> [Affine; 3] {
    let range = |b: &[[f64; 3]; 2], k: usize| [b[0][k], b[1][k]];
    let grid: Option<Vec<Cells>> = cells.map(|count| (0..3).map(|a| self::cells(prog, &format!("z{tag}_{a}"), &p[a], range(pb, a), count)).collect());
    let mut m = [[0usize; 3]; 3];
    for a in 0..3 {
        for b in (0..3).filter(|&b| b != a) {
            let name = format!("m{tag}_{a}{b}");
            let fv = Affine::var(f[b]);
            m[a][b] = match &grid {
                Some(g) => gridded(prog, &name, &g[a], &fv, range(fb, b)),
                None => envelope(prog, &name, &p[a], &fv, range(pb, a), range(fb, b)),
            };
        }
    }
    [(0, 1, 2), (1, 2, 0), (2, 0, 1)].map(|(_, b, c)| Affine { terms: vec![(m[b][c], 1.0), (m[c][b], -1.0)], c: 0.0 })
}

/// The moment `p × f` of a limb whose `(p, f)` lies in one of several mutually exclusive
/// boxes, the one whose binary in `on` is 1 (the caller keeps exactly one on): the
/// two-mode formulation of section 5.2.4.3 (a ground box and a wall box). Disaggregated
/// as [`gridded`] is: `p`, `f` and each `m_ab` split into a part per box, zero unless its
/// box is on, each part in its box and in its box's McCormick envelope (the convex hull
/// of the union of the boxes' envelopes). Variables named `p{tag}_{k}_{a}`,
/// `f{tag}_{k}_{b}`, `m{tag}_{k}_{a}{b}` for box `k`.
pub fn cross_modes(prog: &mut Program, tag: &str, p: &[Affine; 3], f: &[usize; 3], boxes: &[&([[f64; 3]; 2], [[f64; 3]; 2])], on: &[usize]) -> [Affine; 3] {
    let mut p_sum = p.clone();
    let mut f_sum: [Affine; 3] = std::array::from_fn(|b| Affine::var(f[b]));
    let mut m: [[Affine; 3]; 3] = Default::default();
    for (k, ((pb, fb), &z)) in boxes.iter().zip(on).enumerate() {
        let part = |prog: &mut Program, what: &str, a: usize, b: &[[f64; 3]; 2]| {
            let v = prog.var(format!("{what}{tag}_{k}_{a}"), b[0][a].min(0.0), b[1][a].max(0.0));
            within(prog, &format!("{what}{tag}_{k}_{a}"), v, z, [b[0][a], b[1][a]]);
            v
        };
        let pk: [usize; 3] = std::array::from_fn(|a| part(prog, "p", a, pb));
        let fk: [usize; 3] = std::array::from_fn(|b| part(prog, "f", b, fb));
        for a in 0..3 {
            p_sum[a].terms.push((pk[a], -1.0));
            f_sum[a].terms.push((fk[a], -1.0));
            for b in (0..3).filter(|&b| b != a) {
                let name = format!("m{tag}_{k}_{a}{b}");
                let (pr, fr) = ([pb[0][a], pb[1][a]], [fb[0][b], fb[1][b]]);
                let [lo, hi] = product_range(pr, fr);
                let mk = prog.var(name.clone(), lo.min(0.0), hi.max(0.0));
                rows(prog, &name, mk, &Affine::var(pk[a]), &Affine::var(fk[b]), pr, fr, Some(z));
                m[a][b].terms.push((mk, 1.0));
            }
        }
    }
    for (what, sums) in [("p", &p_sum), ("f", &f_sum)] {
        for (a, e) in sums.iter().enumerate() {
            prog.row(format!("{what}{tag}_sum{a}"), e.terms.clone(), Sense::Eq, -e.c);
        }
    }
    [(0, 1, 2), (1, 2, 0), (2, 0, 1)].map(|(_, b, c)| {
        let mut e = m[b][c].clone();
        e.add(&m[c][b], -1.0);
        e
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mip::{self, BranchSettings};

    /// min or max of m with p and f fixed: how far the relaxation lets m stray from p f.
    fn spread(cells: Option<usize>, pv: f64, fv: f64) -> [f64; 2] {
        let (pb, fb) = ([-0.2, 0.3], [-50.0, 100.0]);
        let mut out = [0.0; 2];
        for (s, sign) in [(0, 1.0), (1, -1.0)] {
            let mut prog = Program::default();
            let p = prog.var("p", pb[0], pb[1]);
            let f = prog.var("f", fb[0], fb[1]);
            prog.row("pv", vec![(p, 1.0)], Sense::Eq, pv);
            prog.row("fv", vec![(f, 1.0)], Sense::Eq, fv);
            let m = match cells {
                None => envelope(&mut prog, "m", &Affine::var(p), &Affine::var(f), pb, fb),
                Some(c) => {
                    let grid = super::cells(&mut prog, "p", &Affine::var(p), pb, c);
                    gridded(&mut prog, "m", &grid, &Affine::var(f), fb)
                }
            };
            prog.linear[m] = sign;
            let sol = mip::solve(&prog, &BranchSettings::default()).unwrap();
            out[s] = sol.x[m];
        }
        out
    }

    /// Two disjoint boxes: `(p, f)` lands in the one whose binary is on, and the moment
    /// is the product exactly on that box's corners; in neither box, infeasible.
    #[test]
    fn a_limb_in_one_of_two_boxes_has_its_moment_enveloped_by_that_box() {
        let ground = ([-0.1, -0.5, -0.3], [0.1, 0.5, -0.1]);
        let boxes = [([ground.0, ground.1], [[-20.0, -20.0, 10.0], [20.0, 20.0, 60.0]]), ([[-0.1, 0.5, -0.2], [0.1, 0.7, 0.0]], [[-20.0, -60.0, 0.0], [20.0, -10.0, 40.0]])];
        let solve = |pv: [f64; 3], fv: [f64; 3]| {
            let mut prog = Program::default();
            let pa: [usize; 3] = std::array::from_fn(|a| prog.var(format!("p{a}"), -1.0, 1.0));
            let fa: [usize; 3] = std::array::from_fn(|a| prog.var(format!("f{a}"), -100.0, 100.0));
            for a in 0..3 {
                prog.row(format!("pv{a}"), vec![(pa[a], 1.0)], Sense::Eq, pv[a]);
                prog.row(format!("fv{a}"), vec![(fa[a], 1.0)], Sense::Eq, fv[a]);
            }
            let z = [prog.binary_var("z0"), prog.binary_var("z1")];
            prog.row("one", vec![(z[0], 1.0), (z[1], 1.0)], Sense::Eq, 1.0);
            prog.one_hot.push(z.to_vec());
            let p = pa.map(Affine::var);
            let m = cross_modes(&mut prog, "", &p, &fa, &[&boxes[0], &boxes[1]], &z);
            // The moment's x axis, pinned to its value: m_yz − m_zy = p_y f_z − p_z f_y.
            let want = pv[1] * fv[2] - pv[2] * fv[1];
            prog.row("mx", m[0].terms.clone(), Sense::Eq, want - m[0].c);
            mip::solve(&prog, &BranchSettings::default()).ok().map(|sol| (sol.x[z[1]].round() as usize, sol.x.clone()))
        };
        // A foot on the ground (box 0) and one on the wall (box 1), on their boxes' corners.
        let (mode, _) = solve([0.1, 0.5, -0.3], [20.0, 20.0, 60.0]).expect("in the ground box");
        assert_eq!(mode, 0);
        let (mode, _) = solve([-0.1, 0.7, -0.2], [20.0, -60.0, 40.0]).expect("in the wall box");
        assert_eq!(mode, 1);
        // Between the boxes (p_y 0.5 is both boxes' edge, but f_y = −60 is only the wall's
        // and p_z = −0.3 only the ground's): in neither.
        assert!(solve([0.0, 0.5, -0.3], [0.0, -60.0, 30.0]).is_none(), "(p, f) in no box is infeasible");
    }

    #[test]
    fn the_envelope_holds_the_product_and_the_grid_tightens_it() {
        let (pv, fv) = (0.07, 20.0);
        let exact = pv * fv;
        let one = spread(None, pv, fv);
        assert!(one[0] <= exact + 1e-6 && exact <= one[1] + 1e-6, "the product is in its envelope: {one:?} ∌ {exact}");
        let bound = |cells: f64| 0.5 * 150.0 / (4.0 * cells);
        assert!(one[1] - one[0] > 1.0, "one box is loose in its middle: {one:?}");
        let mut last = one[1] - one[0];
        for cells in [2, 4, 8] {
            let g = spread(Some(cells), pv, fv);
            let width = g[1] - g[0];
            assert!(g[0] <= exact + 1e-6 && exact <= g[1] + 1e-6, "{cells} cells hold the product: {g:?} ∌ {exact}");
            assert!(width <= last + 1e-6, "{cells} cells are no looser than fewer: {width} > {last}");
            assert!((g[0] - exact).abs() <= bound(cells as f64) + 1e-6 && (g[1] - exact).abs() <= bound(cells as f64) + 1e-6, "{cells} cells within the error bound: {g:?} vs {exact}");
            last = width;
        }
        assert!(last < 0.25 * (one[1] - one[0]), "8 cells tighten one box's spread at least 4x: {last} vs {}", one[1] - one[0]);
        // On a cell boundary the grid is exact.
        let g = spread(Some(5), 0.1, fv);
        assert!((g[1] - g[0]).abs() < 1e-5 && (g[0] - 0.1 * fv).abs() < 1e-5, "exact on a cell edge: {g:?}");
    }
}
