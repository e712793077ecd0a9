//! Longitudinal candidate trajectories in the style of Werling, Ziegler, Kammel & Thrun,
//! "Optimal trajectory generation for dynamic street scenarios in a Frenét frame" (ICRA 2010):
//!
//! - **velocity keeping**: a quartic `s(t)` from the current `(v0, a0)` to a terminal speed `v1`
//!   with zero terminal acceleration after `T` (the terminal position is free);
//! - **following**: a quintic `s(t)` from `(0, v0, a0)` to a terminal state `(s1, v1, 0)` after
//!   `T` (the jerk-optimal polynomial between the two states).
//!
//! Both are then held at their terminal speed (`a = 0`) out to the common horizon `H`, so that
//! costs compare like with like. Positions are relative to the ego's position at `t = 0`.

/// Kinematic state along a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Distance travelled since t = 0 [m].
    pub s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Jerk [m/s³].
    pub jerk_mps3: f64,
}

/// A polynomial of degree ≤ 5 over `[0, T]`: `x(t) = Σ c_k t^k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polynomial5 {
    /// Coefficients `c_0 … c_5`.
    pub c: [f64; 6],
}

impl Polynomial5 {
    /// Quintic from `(x0, ẋ0, ẍ0)` at t = 0 to `(x1, ẋ1, ẍ1)` at `t = T` (minimum jerk).
    pub fn quintic(start: [f64; 3], end: [f64; 3], duration_s: f64) -> Self {
        let [x0, v0, a0] = start;
        let [x1, v1, a1] = end;
        let t = duration_s;
        let (t2, t3) = (t * t, t * t * t);
        // Residuals of the quadratic part at T.
        let ds = x1 - (x0 + v0 * t + 0.5 * a0 * t2);
        let dv = v1 - (v0 + a0 * t);
        let da = a1 - a0;
        let c3 = (10.0 * ds - 4.0 * dv * t + 0.5 * da * t2) / t3;
        let c4 = (-15.0 * ds + 7.0 * dv * t - da * t2) / (t3 * t);
        let c5 = (6.0 * ds - 3.0 * dv * t + 0.5 * da * t2) / (t3 * t2);
        Self {
            c: [x0, v0, 0.5 * a0, c3, c4, c5],
        }
    }

    /// Quartic from `(x0, ẋ0, ẍ0)` to `(ẋ1, ẍ1 = 0)` at `t = T`, free end position.
    pub fn quartic_velocity(x0: f64, v0: f64, a0: f64, v1: f64, duration_s: f64) -> Self {
        let t = duration_s;
        // v(T) = v0 + a0 T + 3 c3 T² + 4 c4 T³ = v1 and a(T) = a0 + 6 c3 T + 12 c4 T² = 0.
        let c4 = (v0 + 0.5 * a0 * t - v1) / (2.0 * t * t * t);
        let c3 = -a0 / (6.0 * t) - 2.0 * c4 * t;
        Self {
            c: [x0, v0, 0.5 * a0, c3, c4, 0.0],
        }
    }

    /// Value, first, second and third derivative at `t` (Horner's scheme).
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 4] {
        let c = &self.c;
        let x = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        let j = 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
        [x, v, a, j]
    }
}

/// [`Polynomial5::eval`] of a quartic (`c5 = +0`, as velocity keeping's are) at times
/// `0 ≤ t < ∞`, with the `c5` terms folded into the coefficients, for loops over samples.
///
/// The same bits as `eval`: for such `t` every product with `c5` (`t·c5`, `(t·5)·c5`,
/// `(t·20)·c5`, `(t·60)·c5`) is `+0`, and `x + (+0)` is `x` for every `x` but `−0`, where it
/// is `+0`, which is `x + 0.0` again; so each innermost `(k·c4 + …·c5)` is `k·c4 + 0.0`, worked
/// out once, and every other operation is `eval`'s, on the same operands, in the same order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarticSampler {
    /// `c0, c1, c2, c3, c4 + 0`.
    x: [f64; 5],
    /// `c1, 2·c2, 3·c3, 4·c4 + 0`.
    v: [f64; 4],
    /// `2·c2, 6·c3, 12·c4 + 0`.
    a: [f64; 3],
    /// `6·c3, 24·c4 + 0`.
    j: [f64; 2],
}

impl QuarticSampler {
    /// The sampler of `p`, if it is a quartic (`c5` is `+0`, bit for bit).
    pub fn of(p: &Polynomial5) -> Option<Self> {
        let c = &p.c;
        (c[5].to_bits() == 0).then(|| Self {
            x: [c[0], c[1], c[2], c[3], c[4] + 0.0],
            v: [c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4] + 0.0],
            a: [2.0 * c[2], 6.0 * c[3], 12.0 * c[4] + 0.0],
            j: [6.0 * c[3], 24.0 * c[4] + 0.0],
        })
    }

    /// `eval(t)` for `0 ≤ t < ∞` (see the type).
    #[inline(always)]
    pub fn eval(&self, t: f64) -> [f64; 4] {
        let (x, v, a, j) = (&self.x, &self.v, &self.a, &self.j);
        [
            x[0] + t * (x[1] + t * (x[2] + t * (x[3] + t * x[4]))),
            v[0] + t * (v[1] + t * (v[2] + t * v[3])),
            a[0] + t * (a[1] + t * a[2]),
            j[0] + t * j[1],
        ]
    }
}

/// A candidate speed trajectory: a polynomial over `[0, T]`, then held at its terminal speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedTrajectory {
    poly: Polynomial5,
    duration_s: f64,
    end_s_m: f64,
    end_v_mps: f64,
}

impl SpeedTrajectory {
    fn from_poly(poly: Polynomial5, duration_s: f64) -> Self {
        let [s, v, _, _] = poly.eval(duration_s);
        Self {
            poly,
            duration_s,
            end_s_m: s,
            end_v_mps: v,
        }
    }

    /// Velocity keeping: quartic from `(v0, a0)` to `v1` [m/s] with zero terminal acceleration
    /// after `T` [s].
    pub fn velocity_keeping(v0_mps: f64, a0_mps2: f64, v1_mps: f64, duration_s: f64) -> Self {
        Self::from_poly(
            Polynomial5::quartic_velocity(0.0, v0_mps, a0_mps2, v1_mps, duration_s),
            duration_s,
        )
    }

    /// Following: quintic from `(0, v0, a0)` to `(s1, v1, 0)` after `T` [s]; `s1` [m] relative
    /// to the ego's position now.
    pub fn following(v0_mps: f64, a0_mps2: f64, s1_m: f64, v1_mps: f64, duration_s: f64) -> Self {
        Self::from_poly(
            Polynomial5::quintic([0.0, v0_mps, a0_mps2], [s1_m, v1_mps, 0.0], duration_s),
            duration_s,
        )
    }

    /// The polynomial over `[0, T]`.
    pub fn polynomial(&self) -> &Polynomial5 {
        &self.poly
    }

    /// Position `s(T)` [m] at the end of the polynomial part.
    pub fn end_position_m(&self) -> f64 {
        self.end_s_m
    }

    /// Manoeuvre duration `T` [s].
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Terminal speed `v(T)` [m/s], held afterwards.
    pub fn terminal_speed_mps(&self) -> f64 {
        self.end_v_mps
    }

    /// Highest speed [m/s] over `[0, T]`: at an end or where the acceleration (a quadratic
    /// or linear in `t` for these families) vanishes.
    #[inline]
    pub fn max_speed_until_end_mps(&self) -> f64 {
        let c = &self.poly.c;
        let t_end = self.duration_s;
        let mut v_max = self.poly.eval(0.0)[1].max(self.end_v_mps);
        // a(t) = 2c2 + 6c3 t + 12c4 t² + 20c5 t³; for the quintic (c5 ≠ 0) fall back to sampling.
        let mut consider = |t: f64| {
            if t > 0.0 && t < t_end {
                v_max = v_max.max(self.poly.eval(t)[1]);
            }
        };
        if c[5] != 0.0 {
            for k in 1..64 {
                consider(t_end * k as f64 / 64.0);
            }
            // Sampling may miss the peak slightly: not a bound, so widen by the worst case.
            return v_max + t_end / 64.0 * self.max_abs_accel_bound();
        }
        let (qa, qb, qc) = (12.0 * c[4], 6.0 * c[3], 2.0 * c[2]);
        if qa.abs() > 1e-12 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                consider((-qb + r) / (2.0 * qa));
                consider((-qb - r) / (2.0 * qa));
            }
        } else if qb.abs() > 1e-12 {
            consider(-qc / qb);
        }
        v_max
    }

    /// A bound on |a| over `[0, T]` from the coefficients [m/s²].
    fn max_abs_accel_bound(&self) -> f64 {
        let c = &self.poly.c;
        let t = self.duration_s;
        2.0 * c[2].abs()
            + 6.0 * c[3].abs() * t
            + 12.0 * c[4].abs() * t * t
            + 20.0 * c[5].abs() * t * t * t
    }

    /// Position [m] and speed [m/s] only, at time `t` [s] ≥ 0 (cheaper than [`Self::at`]).
    #[inline]
    pub fn position_speed(&self, t_s: f64) -> (f64, f64) {
        if t_s <= self.duration_s {
            let c = &self.poly.c;
            let t = t_s;
            let s = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
            let v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
            (s, v)
        } else {
            (
                self.end_s_m + self.end_v_mps * (t_s - self.duration_s),
                self.end_v_mps,
            )
        }
    }

    /// [`QuarticSampler`] of the polynomial part, if it is a quartic: its `eval(t)` is
    /// [`SpeedTrajectory::at`]'s state for `0 ≤ t ≤ T`, bit for bit.
    pub fn quartic_sampler(&self) -> Option<QuarticSampler> {
        QuarticSampler::of(&self.poly)
    }

    /// State at time `t` [s] ≥ 0; beyond `T` the trajectory holds `v(T)` with `a = 0`.
    #[inline]
    pub fn at(&self, t_s: f64) -> Kinematics {
        if t_s <= self.duration_s {
            let [s, v, a, j] = self.poly.eval(t_s);
            Kinematics {
                s_m: s,
                v_mps: v,
                a_mps2: a,
                jerk_mps3: j,
            }
        } else {
            Kinematics {
                s_m: self.end_s_m + self.end_v_mps * (t_s - self.duration_s),
                v_mps: self.end_v_mps,
                a_mps2: 0.0,
                jerk_mps3: 0.0,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartic_sampler_is_eval_bit_for_bit() {
        let bits = |x: [f64; 4]| x.map(f64::to_bits);
        let mut cases = Vec::new();
        for (v0, a0, v1) in [
            (20.0, 0.7, 28.0),
            (0.0, 0.0, 0.0),
            (-0.0, -0.0, 0.0),
            (13.9, -1.3, 4.1),
        ] {
            for t in [0.4, 1.0, 3.7, 6.0, 8.0] {
                cases.push(SpeedTrajectory::velocity_keeping(v0, a0, v1, t).poly);
            }
        }
        // Signed zeros where the folding matters (`−0 + (+0)` is `+0`).
        cases.push(Polynomial5 {
            c: [0.0, -0.0, -0.0, -0.0, -0.0, 0.0],
        });
        cases.push(Polynomial5 {
            c: [-0.0, 1.0, -0.0, 0.25, -0.0, 0.0],
        });
        for p in &cases {
            let q = QuarticSampler::of(p).unwrap();
            for k in 0..=200u32 {
                let t = f64::from(k) * 0.05;
                assert_eq!(bits(q.eval(t)), bits(p.eval(t)), "{p:?} at {t}");
            }
        }
        // Only quartics whose c5 is +0.
        let quintic = SpeedTrajectory::following(20.0, 0.3, 60.0, 24.0, 5.0);
        assert!(quintic.quartic_sampler().is_none());
        assert!(
            QuarticSampler::of(&Polynomial5 {
                c: [0.0, 1.0, 0.0, 0.0, 0.0, -0.0]
            })
            .is_none()
        );
    }

    #[test]
    fn quartic_meets_boundary_conditions() {
        let tr = SpeedTrajectory::velocity_keeping(20.0, 0.7, 28.0, 6.0);
        let k0 = tr.at(0.0);
        assert!((k0.v_mps - 20.0).abs() < 1e-12 && (k0.a_mps2 - 0.7).abs() < 1e-12);
        let k1 = tr.at(6.0);
        assert!((k1.v_mps - 28.0).abs() < 1e-9, "{k1:?}");
        assert!(k1.a_mps2.abs() < 1e-9);
        // Held afterwards.
        let k2 = tr.at(9.0);
        assert_eq!(k2.v_mps, tr.terminal_speed_mps());
        assert!((k2.s_m - (k1.s_m + 3.0 * k1.v_mps)).abs() < 1e-9);
    }

    #[test]
    fn quintic_meets_boundary_conditions() {
        let p = Polynomial5::quintic([1.0, 2.0, -0.5], [80.0, 15.0, 0.3], 7.0);
        let [x0, v0, a0, _] = p.eval(0.0);
        let [x1, v1, a1, _] = p.eval(7.0);
        for (got, want) in [
            (x0, 1.0),
            (v0, 2.0),
            (a0, -0.5),
            (x1, 80.0),
            (v1, 15.0),
            (a1, 0.3),
        ] {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
    }

    #[test]
    fn max_speed_bounds_every_sample() {
        for (v0, a0, v1, t) in [
            (20.0, 1.5, 25.0, 6.0),
            (30.0, -1.0, 31.0, 4.0),
            (10.0, 2.0, 8.0, 10.0),
        ] {
            let tr = SpeedTrajectory::velocity_keeping(v0, a0, v1, t);
            let dense = (0..=1000)
                .map(|k| tr.at(t * k as f64 / 1000.0).v_mps)
                .fold(f64::MIN, f64::max);
            let bound = tr.max_speed_until_end_mps();
            assert!(
                bound >= dense - 1e-9 && bound <= dense + 1e-3,
                "{bound} vs {dense}"
            );
        }
        let tr = SpeedTrajectory::following(20.0, 1.0, 250.0, 24.0, 9.0);
        let dense = (0..=1000)
            .map(|k| tr.at(9.0 * k as f64 / 1000.0).v_mps)
            .fold(f64::MIN, f64::max);
        assert!(tr.max_speed_until_end_mps() >= dense - 1e-9);
    }

    #[test]
    fn derivatives_are_consistent() {
        let tr = SpeedTrajectory::following(25.0, -0.4, 180.0, 18.0, 8.0);
        let h = 1e-5;
        for &t in &[0.5, 3.0, 7.5] {
            let (k, kp, km) = (tr.at(t), tr.at(t + h), tr.at(t - h));
            assert!(((kp.s_m - km.s_m) / (2.0 * h) - k.v_mps).abs() < 1e-5);
            assert!(((kp.v_mps - km.v_mps) / (2.0 * h) - k.a_mps2).abs() < 1e-5);
            assert!(((kp.a_mps2 - km.a_mps2) / (2.0 * h) - k.jerk_mps3).abs() < 1e-4);
        }
    }
}
