//! One value per degree of freedom, stored inline: measured states, torques and frames are
//! copied every control tick without allocating.

use std::ops::{Deref, DerefMut};

/// The most degrees of freedom a robot may have; a URDF with more is refused when loaded.
pub const MAX_DOFS: usize = 32;

/// A value per degree of freedom (joint angles [rad], speeds [rad/s], torques [N·m]), by DoF
/// index; a slice of up to [`MAX_DOFS`] values.
#[derive(Clone, Copy)]
pub struct JointVector {
    len: usize,
    data: [f64; MAX_DOFS],
}

impl JointVector {
    /// `n` zeros. Panics beyond [`MAX_DOFS`], which a loaded model never asks for.
    pub fn zeros(n: usize) -> Self {
        assert!(n <= MAX_DOFS, "{n} degrees of freedom, at most {MAX_DOFS}");
        Self {
            len: n,
            data: [0.0; MAX_DOFS],
        }
    }

    /// A copy of `values`. Panics beyond [`MAX_DOFS`].
    pub fn from_slice(values: &[f64]) -> Self {
        let mut v = Self::zeros(values.len());
        v.copy_from_slice(values);
        v
    }
}

impl Default for JointVector {
    fn default() -> Self {
        Self::zeros(0)
    }
}

impl Deref for JointVector {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.data[..self.len]
    }
}

impl DerefMut for JointVector {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.data[..self.len]
    }
}

impl PartialEq for JointVector {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl std::fmt::Debug for JointVector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl FromIterator<f64> for JointVector {
    /// Panics beyond [`MAX_DOFS`] values.
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut v = Self::zeros(0);
        for x in iter {
            assert!(v.len < MAX_DOFS, "more than {MAX_DOFS} degrees of freedom");
            v.data[v.len] = x;
            v.len += 1;
        }
        v
    }
}

impl From<&[f64]> for JointVector {
    fn from(values: &[f64]) -> Self {
        Self::from_slice(values)
    }
}

impl From<Vec<f64>> for JointVector {
    fn from(values: Vec<f64>) -> Self {
        Self::from_slice(&values)
    }
}

impl<const N: usize> From<[f64; N]> for JointVector {
    fn from(values: [f64; N]) -> Self {
        Self::from_slice(&values)
    }
}

impl<'a> IntoIterator for &'a JointVector {
    type Item = &'a f64;
    type IntoIter = std::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}
