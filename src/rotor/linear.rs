//! The linear part of a model, assembled (docs/model-file.md §Assembly): M q̈ + C q̇ + K q =
//! f_g + (the nonlinear elements' forces), over the coordinates in node order.
//!
//! A spring between nodes a and b with block k = [[kxx, kxy], [kyx, kyy]] pulls a with
//! −k·(q_a − q_b) and b with the opposite: +k on the (a, a) and (b, b) blocks, −k on (a, b)
//! and (b, a). To the ground only the (a, a) block. Dampers likewise with c and velocities.

use super::element::Kind;
use super::{Element, Rotor};
use nalgebra::{DMatrix, DVector};

/// The assembled linear part.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    pub mass: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    /// Gravity on every coordinate [N]: −m·g on each y, zero without gravity.
    pub gravity: DVector<f64>,
}

impl Linear {
    /// The first-order state matrix [[0, I], [−M⁻¹K, −M⁻¹C]] of the linear part alone.
    pub fn state_matrix(&self) -> DMatrix<f64> {
        let n = self.mass.nrows();
        let inv = self
            .mass
            .clone()
            .try_inverse()
            .expect("every coordinate has a positive mass");
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n))
            .copy_from(&DMatrix::identity(n, n));
        a.view_mut((n, 0), (n, n))
            .copy_from(&(-&inv * &self.stiffness));
        a.view_mut((n, n), (n, n))
            .copy_from(&(-&inv * &self.damping));
        a
    }
}

/// Assembles M, C, K and the gravity forces of `rotor`.
pub fn assemble(rotor: &Rotor) -> Linear {
    let n = rotor.n_coords();
    let masses = rotor.coord_masses();
    let mut stiffness = DMatrix::zeros(n, n);
    let mut damping = DMatrix::zeros(n, n);
    for e in &rotor.elements {
        match e.kind {
            Kind::Spring => add_block(rotor, &mut stiffness, e, ["kxx", "kxy", "kyx", "kyy"]),
            Kind::Damper => add_block(rotor, &mut damping, e, ["cxx", "cxy", "cyx", "cyy"]),
            Kind::BallBearing | Kind::Rub | Kind::Imbalance => {}
        }
    }
    let g = if rotor.gravity { rotor.g } else { 0.0 };
    Linear {
        mass: DMatrix::from_diagonal(&DVector::from_vec(masses.clone())),
        damping,
        stiffness,
        gravity: DVector::from_iterator(
            n,
            masses
                .iter()
                .enumerate()
                .map(|(i, m)| if i % 2 == 1 { -m * g } else { 0.0 }),
        ),
    }
}

/// Adds an element's 2 × 2 block `[xx, xy; yx, yy]` between its nodes.
fn add_block(rotor: &Rotor, m: &mut DMatrix<f64>, e: &Element, names: [&str; 4]) {
    let [xx, xy, yx, yy] = names.map(|f| e.value(f));
    let block = [[xx, xy], [yx, yy]];
    let a = e.nodes[0]
        .map(|n| rotor.coord(n))
        .expect("the first node is a node");
    let b = e.nodes[1].map(|n| rotor.coord(n));
    for (i, row) in block.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            m[(a + i, a + j)] += v;
            if let Some(b) = b {
                m[(b + i, b + j)] += v;
                m[(a + i, b + j)] -= v;
                m[(b + i, a + j)] -= v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spring_between_two_nodes_and_one_to_ground_assemble_by_hand() {
        // Two nodes: a (2 kg) on a cross-coupled spring to b (3 kg), b on an isotropic
        // spring to the ground, a damper on a to the ground, gravity 10 m/s².
        let r = super::super::file::parse(
            r#"
            name = "two"
            gravity = true
            g = 10.0
            [[node]]
            name = "a"
            mass = 2.0
            [[node]]
            name = "b"
            mass = 3.0
            [[element]]
            kind = "spring"
            name = "ab"
            between = ["a", "b"]
            kxx = 1.0
            kyy = 2.0
            kxy = 0.5
            kyx = -0.25
            [[element]]
            kind = "spring"
            name = "bg"
            between = ["b", "ground"]
            k = 7.0
            [[element]]
            kind = "damper"
            name = "ag"
            between = ["a", "ground"]
            cxx = 4.0
            cyx = 0.125
            "#,
        )
        .unwrap();
        let l = assemble(&r);
        #[rustfmt::skip]
        let k = DMatrix::from_row_slice(4, 4, &[
             1.0,   0.5, -1.0,        -0.5,
            -0.25,  2.0,  0.25,       -2.0,
            -1.0,  -0.5,  1.0 + 7.0,   0.5,
             0.25, -2.0, -0.25,        2.0 + 7.0,
        ]);
        assert_eq!(l.stiffness, k);
        #[rustfmt::skip]
        let c = DMatrix::from_row_slice(4, 4, &[
            4.0,   0.0, 0.0, 0.0,
            0.125, 0.0, 0.0, 0.0,
            0.0,   0.0, 0.0, 0.0,
            0.0,   0.0, 0.0, 0.0,
        ]);
        assert_eq!(l.damping, c);
        assert_eq!(
            l.mass,
            DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 2.0, 3.0, 3.0]))
        );
        assert_eq!(l.gravity.as_slice(), [0.0, -20.0, 0.0, -30.0]);
        // ẍ of a under a unit x displacement of a: −kxx/m_a.
        let a = l.state_matrix();
        assert_eq!(a[(4, 0)], -0.5);
        assert_eq!(a[(0, 4)], 1.0);
        assert_eq!(a[(5, 4)], -0.125 / 2.0);
    }
}
