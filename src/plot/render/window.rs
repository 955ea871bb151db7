//! The visible window of a panel and the clipping of polylines to it.

/// The visible window of a panel, in data units, with its axis scales.
#[derive(Clone, Copy)]
pub(super) struct Window {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub xlog: bool,
    pub ylog: bool,
}

impl Window {
    fn fwd(v: f64, log: bool) -> f64 {
        if log {
            v.log10()
        } else {
            v
        }
    }

    fn inv(v: f64, log: bool) -> f64 {
        if log {
            10f64.powf(v)
        } else {
            v
        }
    }

    /// Transformed (linear-in-pixels) coordinates; `None` if not drawable.
    pub fn t(&self, p: (f64, f64)) -> Option<(f64, f64)> {
        let q = (Self::fwd(p.0, self.xlog), Self::fwd(p.1, self.ylog));
        (q.0.is_finite() && q.1.is_finite()).then_some(q)
    }

    fn back(&self, q: (f64, f64)) -> (f64, f64) {
        (Self::inv(q.0, self.xlog), Self::inv(q.1, self.ylog))
    }

    pub fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        (
            (
                Self::fwd(self.x.0, self.xlog),
                Self::fwd(self.x.1, self.xlog),
            ),
            (
                Self::fwd(self.y.0, self.ylog),
                Self::fwd(self.y.1, self.ylog),
            ),
        )
    }

    pub fn contains(&self, p: (f64, f64)) -> bool {
        let ((x0, x1), (y0, y1)) = self.bounds();
        self.t(p)
            .is_some_and(|q| q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1)
    }

    /// Clamps a point into the window (for bars and error bars).
    pub fn clamp(&self, p: (f64, f64)) -> (f64, f64) {
        (p.0.clamp(self.x.0, self.x.1), p.1.clamp(self.y.0, self.y.1))
    }

    /// Clips a polyline to the window (Liang–Barsky per segment, in pixel-linear coordinates):
    /// plotters would otherwise pull outside points onto the edge and bend the line.
    pub fn clip(&self, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut open = false;
        for w in pts.windows(2) {
            let (Some(a), Some(b)) = (self.t(w[0]), self.t(w[1])) else {
                open = false;
                continue;
            };
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            let mut inside = true;
            for (p, q) in [
                (-dx, a.0 - x0),
                (dx, x1 - a.0),
                (-dy, a.1 - y0),
                (dy, y1 - a.1),
            ] {
                if p == 0.0 {
                    if q < 0.0 {
                        inside = false;
                    }
                } else {
                    let r = q / p;
                    if p < 0.0 {
                        t0 = t0.max(r);
                    } else {
                        t1 = t1.min(r);
                    }
                }
            }
            if !inside || t0 > t1 {
                open = false;
                continue;
            }
            let ca = (a.0 + t0 * dx, a.1 + t0 * dy);
            let cb = (a.0 + t1 * dx, a.1 + t1 * dy);
            if !(open && t0 == 0.0) {
                runs.push(vec![self.back(ca)]);
            }
            if let Some(run) = runs.last_mut() {
                run.push(self.back(cb));
            }
            open = t1 == 1.0;
        }
        runs
    }
}
