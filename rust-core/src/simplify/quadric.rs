//! Error quadrics in `N` dimensions (Garland & Heckbert 1997 for `N = 3`,
//! their 1998 generalisation to position + attributes for `N > 3`).
//!
//! `Q(x) = xᵀ A x + 2 bᵀ x + c`, the sum of squared distances from `x` to the
//! planes (affine 2-flats in `R^N`) of the faces around a vertex, each
//! weighted by its area.

// Dense small-matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

/// A symmetric `N`-dimensional quadric.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadric<const N: usize> {
    pub a: [[f64; N]; N],
    pub b: [f64; N],
    pub c: f64,
}

impl<const N: usize> Default for Quadric<N> {
    fn default() -> Self {
        Quadric {
            a: [[0.0; N]; N],
            b: [0.0; N],
            c: 0.0,
        }
    }
}

fn dot<const N: usize>(x: &[f64; N], y: &[f64; N]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

fn sub<const N: usize>(x: &[f64; N], y: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| x[i] - y[i])
}

impl<const N: usize> Quadric<N> {
    /// The quadric of the 2-flat through `p` (GH98 §3): squared distance to
    /// the plane spanned by `p1 − p0` and `p2 − p0`, times `weight`.
    /// `None` for a degenerate triangle.
    pub fn from_triangle(p: [[f64; N]; 3], weight: f64) -> Option<Quadric<N>> {
        let d1 = sub(&p[1], &p[0]);
        let l1 = dot(&d1, &d1).sqrt();
        if l1 <= 0.0 || !l1.is_finite() {
            return None;
        }
        let e1: [f64; N] = std::array::from_fn(|i| d1[i] / l1);
        let d2 = sub(&p[2], &p[0]);
        let proj = dot(&e1, &d2);
        let r: [f64; N] = std::array::from_fn(|i| d2[i] - proj * e1[i]);
        let l2 = dot(&r, &r).sqrt();
        if l2 <= 1e-300 || !l2.is_finite() {
            return None;
        }
        let e2: [f64; N] = std::array::from_fn(|i| r[i] / l2);
        let p0 = &p[0];
        let (pe1, pe2) = (dot(p0, &e1), dot(p0, &e2));
        let mut q = Quadric::default();
        for i in 0..N {
            for j in 0..N {
                let id = if i == j { 1.0 } else { 0.0 };
                q.a[i][j] = weight * (id - e1[i] * e1[j] - e2[i] * e2[j]);
            }
            q.b[i] = weight * (pe1 * e1[i] + pe2 * e2[i] - p0[i]);
        }
        q.c = weight * (dot(p0, p0) - pe1 * pe1 - pe2 * pe2);
        Some(q)
    }

    /// The quadric of the plane `n·x + d = 0` in the first three coordinates
    /// (attributes unconstrained), times `weight`; `n` must be unit length.
    pub fn from_plane(n: [f64; 3], d: f64, weight: f64) -> Quadric<N> {
        let mut q = Quadric::default();
        for i in 0..3 {
            for j in 0..3 {
                q.a[i][j] = weight * n[i] * n[j];
            }
            q.b[i] = weight * d * n[i];
        }
        q.c = weight * d * d;
        q
    }

    /// `Q(x)`, clamped at 0 against rounding.
    pub fn eval(&self, x: &[f64; N]) -> f64 {
        let mut s = self.c;
        for i in 0..N {
            let mut ax = 0.0;
            for j in 0..N {
                ax += self.a[i][j] * x[j];
            }
            s += x[i] * ax + 2.0 * self.b[i] * x[i];
        }
        s.max(0.0)
    }

    pub fn add(&self, o: &Quadric<N>) -> Quadric<N> {
        let mut q = *self;
        for i in 0..N {
            for j in 0..N {
                q.a[i][j] += o.a[i][j];
            }
            q.b[i] += o.b[i];
        }
        q.c += o.c;
        q
    }

    pub fn scale(&self, s: f64) -> Quadric<N> {
        let mut q = *self;
        for row in q.a.iter_mut() {
            for v in row.iter_mut() {
                *v *= s;
            }
        }
        for v in q.b.iter_mut() {
            *v *= s;
        }
        q.c *= s;
        q
    }

    /// The minimiser of `Q`, solving `A x = −b` by Gaussian elimination with
    /// partial pivoting; `None` when `A` is (numerically) singular.
    pub fn minimizer(&self) -> Option<[f64; N]> {
        let mut m = self.a;
        let mut rhs: [f64; N] = std::array::from_fn(|i| -self.b[i]);
        let scale = (0..N).map(|i| m[i][i].abs()).fold(0.0, f64::max);
        if scale <= 0.0 || !scale.is_finite() {
            return None;
        }
        for col in 0..N {
            let piv = (col..N)
                .max_by(|&x, &y| m[x][col].abs().total_cmp(&m[y][col].abs()))
                .unwrap_or(col);
            if m[piv][col].abs() <= 1e-9 * scale {
                return None;
            }
            m.swap(col, piv);
            rhs.swap(col, piv);
            for row in col + 1..N {
                let f = m[row][col] / m[col][col];
                if f != 0.0 {
                    for k in col..N {
                        m[row][k] -= f * m[col][k];
                    }
                    rhs[row] -= f * rhs[col];
                }
            }
        }
        let mut x = [0.0; N];
        for row in (0..N).rev() {
            let mut s = rhs[row];
            for k in row + 1..N {
                s -= m[row][k] * x[k];
            }
            x[row] = s / m[row][row];
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_distance_and_minimizer() {
        // Three planes x=1, y=2, z=3 meet at (1,2,3).
        let q = Quadric::<3>::from_plane([1.0, 0.0, 0.0], -1.0, 1.0)
            .add(&Quadric::from_plane([0.0, 1.0, 0.0], -2.0, 1.0))
            .add(&Quadric::from_plane([0.0, 0.0, 1.0], -3.0, 1.0));
        let x = q.minimizer().unwrap();
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
        assert!(q.eval(&x) < 1e-20);
        assert!((q.eval(&[0.0, 2.0, 3.0]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn triangle_quadric_is_squared_plane_distance() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let q = Quadric::<3>::from_triangle(t, 1.0).unwrap();
        assert!((q.eval(&[5.0, -3.0, 2.0]) - 4.0).abs() < 1e-12);
        // A single plane has no unique minimiser.
        assert!(q.minimizer().is_none());
        // 5-D: distance includes the attribute offset from the flat.
        let t5 = [
            [0.0, 0.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 1.0],
        ];
        let q5 = Quadric::<5>::from_triangle(t5, 1.0).unwrap();
        assert!(q5.eval(&[0.5, 0.5, 0.0, 0.5, 0.5]) < 1e-12);
        assert!((q5.eval(&[0.0, 0.0, 2.0, 0.0, 0.0]) - 4.0).abs() < 1e-12);
        assert!(Quadric::<3>::from_triangle([[0.0; 3]; 3], 1.0).is_none());
    }
}
