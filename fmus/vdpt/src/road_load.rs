//! Coast-down road load F = A + B v + C v² (EPA Test Car List form).

/// Road-load coefficients of the EPA coast-down form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadLoad {
    /// Constant term A [N] (rolling resistance, mostly).
    pub a_n: f64,
    /// Linear term B [N·s/m].
    pub b_n_s_per_m: f64,
    /// Quadratic term C [N·s²/m²] (aerodynamic drag, mostly).
    pub c_n_s2_per_m2: f64,
}

impl RoadLoad {
    /// Road-load force [N] opposing motion at speed `v` [m/s] ≥ 0; zero at standstill (the A term is
    /// a rolling resistance: it never drives the vehicle backwards, the standstill logic holds it).
    #[inline]
    pub fn force_n(&self, v_m_per_s: f64) -> f64 {
        if v_m_per_s <= 0.0 {
            return 0.0;
        }
        self.a_n + v_m_per_s * (self.b_n_s_per_m + self.c_n_s2_per_m2 * v_m_per_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_test_car_list_in_imperial_units() {
        // EPA MY2022 Camry 2.5 L: A = 25.587 lbf, B = 0.19688 lbf/mph, C = 0.016371 lbf/mph².
        let rl = RoadLoad {
            a_n: 113.8,
            b_n_s_per_m: 1.959,
            c_n_s2_per_m2: 0.3644,
        };
        let lbf = 4.448_221_615_260_5;
        let mph = 60.0;
        let v = mph * 0.447_04;
        let expected = (25.587 + 0.19688 * mph + 0.016371 * mph * mph) * lbf;
        assert!((rl.force_n(v) - expected).abs() / expected < 2e-3);
        assert_eq!(rl.force_n(0.0), 0.0);
        assert!(rl.force_n(10.0) > rl.force_n(5.0));
    }
}
