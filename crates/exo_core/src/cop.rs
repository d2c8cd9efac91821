//! Centre of pressure from a foot's sensor forces: the paper's tipping-moment equation.

/// CoP of one foot, in its foot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cop {
    /// The point C on the sole plane, foot frame (x forward, y left, z up), m.
    pub point: [f64; 3],
    /// Total normal force `sum F_i · n`, N.
    pub normal_force: f64,
    /// Whether the foot bears load (normal force above the threshold); when false `point` is the
    /// reference point given to [`cop`], never NaN.
    pub loaded: bool,
}

/// Solves `[sum_i (C - O_i) x F_i] x n = 0` for C on the plane `z = sole_z` of the foot frame,
/// with `n` = +z: the tipping moment (its component tangent to the sole) vanishes at C.
///
/// Writing `r_i = O_i - C` and `h_i = O_i,z - sole_z`, the two tangential moment components give
/// `C_x = (sum O_ix F_iz - sum h_i F_ix) / sum F_iz` and
/// `C_y = (sum O_iy F_iz - sum h_i F_iy) / sum F_iz`.
/// `points` and `forces` are in the foot frame (m, N). Below `min_force` newtons of total normal
/// force the foot counts as unloaded and `fallback` is returned.
pub fn cop(points: &[[f64; 3]], forces: &[[f64; 3]], sole_z: f64, min_force: f64, fallback: [f64; 3]) -> Cop {
    let (mut fz, mut mx, mut my) = (0.0, 0.0, 0.0);
    for (o, f) in points.iter().zip(forces) {
        let h = o[2] - sole_z;
        fz += f[2];
        mx += o[0] * f[2] - h * f[0];
        my += o[1] * f[2] - h * f[1];
    }
    if fz > min_force {
        Cop { point: [mx / fz, my / fz, sole_z], normal_force: fz, loaded: true }
    } else {
        Cop { point: fallback, normal_force: fz.max(0.0), loaded: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    }

    /// The tipping moment `[sum (C - O_i) x F_i] x n` at C (n = z).
    fn tipping(c: [f64; 3], pts: &[[f64; 3]], fs: &[[f64; 3]]) -> [f64; 3] {
        let mut m = [0.0; 3];
        for (o, f) in pts.iter().zip(fs) {
            let r = [c[0] - o[0], c[1] - o[1], c[2] - o[2]];
            let t = cross(r, *f);
            for k in 0..3 {
                m[k] += t[k];
            }
        }
        cross(m, [0.0, 0.0, 1.0])
    }

    const PTS: [[f64; 3]; 4] = [[0.1, 0.045, 0.0], [0.1, -0.045, 0.0], [-0.1, 0.045, 0.0], [-0.1, -0.045, 0.0]];

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-6 * b.abs().max(1e-3)
    }

    #[test]
    fn uneven_vertical_loads() {
        let fs = [[0.0, 0.0, 40.0], [0.0, 0.0, 20.0], [0.0, 0.0, 30.0], [0.0, 0.0, 10.0]];
        let c = cop(&PTS, &fs, 0.0, 1.0, [0.0; 3]);
        // By hand: x = (0.1*60 - 0.1*40)/100 = 0.02; y = 0.045*(40-20+30-10)/100 = 0.018.
        assert!(close(c.point[0], 0.02) && close(c.point[1], 0.018), "{c:?}");
        assert!(c.loaded && close(c.normal_force, 100.0));
    }

    #[test]
    fn one_sensor_unloaded() {
        let fs = [[0.0, 0.0, 0.0], [0.0, 0.0, 50.0], [0.0, 0.0, 25.0], [0.0, 0.0, 25.0]];
        let c = cop(&PTS, &fs, 0.0, 1.0, [0.0; 3]);
        // x = (0.1*50 - 0.1*50)/100 = 0; y = 0.045*(-50 + 25 - 25)/100 = -0.0225.
        assert!(close(c.point[0], 0.0) && close(c.point[1], -0.0225), "{c:?}");
    }

    #[test]
    fn shear_with_sensors_above_the_sole() {
        // Measurement points 2 cm above the sole: shear forces add tipping moment.
        let pts: Vec<[f64; 3]> = PTS.iter().map(|p| [p[0], p[1], 0.02]).collect();
        let fs = [[5.0, 1.0, 40.0], [5.0, -2.0, 20.0], [3.0, 0.0, 30.0], [2.0, 1.0, 10.0]];
        let c = cop(&pts, &fs, 0.0, 1.0, [0.0; 3]);
        // x = (0.1*60 - 0.1*40 - 0.02*15)/100 = 0.017; y = (0.045*40 - 0.02*0)/100 = 0.018.
        assert!(close(c.point[0], 0.017) && close(c.point[1], 0.018), "{c:?}");
        let t = tipping(c.point, &pts, &fs);
        assert!(t.iter().all(|v| v.abs() < 1e-9), "tipping moment {t:?}");
    }

    #[test]
    fn unloaded_foot_is_defined() {
        let c = cop(&PTS, &[[0.0; 3]; 4], 0.0, 1.0, [0.015, 0.0, -0.05]);
        assert!(!c.loaded);
        assert_eq!(c.point, [0.015, 0.0, -0.05]);
        assert!(c.point.iter().all(|v| v.is_finite()));
    }
}
