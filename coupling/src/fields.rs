//! The per-cell field blocks exchanged every fluid step, in protocol layout.
//!
//! Each block is one contiguous `[f64]`, component-major: component `c` of a field occupies
//! `data[c * n .. (c + 1) * n]` for `n` cells (cell order as in [`crate::grid`]). The same layout
//! is what travels in a message payload (see PROTOCOL.md), so a block can be written into a
//! loaned sample with one copy and read from a received sample without any.

/// Number of scalar components DEM sends per cell: eps_g, beta, beta*u_p (x, y, z).
pub const DEM_COMPONENTS: usize = 5;
/// Number of scalar components the fluid sends per cell: u_g (x, y, z), grad p (x, y, z).
pub const FLUID_COMPONENTS: usize = 6;

/// DEM -> fluid fields of one step, owned.
///
/// * `eps_g` - gas volume fraction (dimensionless); 1 in covered cells.
/// * `beta` - sum over particles of `w V_p beta_p` divided by the cell's fluid volume
///   (kg/(m^3 s)).
/// * `beta_up` - the same sum weighted with `u_p`, component c (kg/(m^2 s^2)).
#[derive(Debug, Clone, PartialEq)]
pub struct DemFields {
    n: usize,
    data: Vec<f64>,
}

impl DemFields {
    /// Zeroed block for `n` cells.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            data: vec![0.0; DEM_COMPONENTS * n],
        }
    }
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.n
    }
    /// Gas volume fraction per cell (dimensionless).
    pub fn eps_g(&self) -> &[f64] {
        &self.data[..self.n]
    }
    /// Drag coefficient sum per cell (kg/(m^3 s)).
    pub fn beta(&self) -> &[f64] {
        &self.data[self.n..2 * self.n]
    }
    /// Component `c` (0..3) of beta*u_p per cell (kg/(m^2 s^2)).
    pub fn beta_up(&self, c: usize) -> &[f64] {
        assert!(c < 3, "beta_up component {c} out of range 0..3");
        &self.data[(2 + c) * self.n..(3 + c) * self.n]
    }
    /// The whole block in protocol order.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }
    /// The whole block, mutable (used by deposition).
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }
}

/// Fluid -> DEM fields of one step, borrowed (typically straight from a received sample).
#[derive(Debug, Clone, Copy)]
pub struct FluidFieldsView<'a> {
    n: usize,
    data: &'a [f64],
}

impl<'a> FluidFieldsView<'a> {
    /// Views `data` (length `6 n`) as the fluid block of `n` cells.
    ///
    /// # Errors
    /// [`crate::CouplingError::LengthMismatch`] if `data.len() != 6 n`.
    pub fn new(n: usize, data: &'a [f64]) -> crate::Result<Self> {
        if data.len() != FLUID_COMPONENTS * n {
            return Err(crate::CouplingError::LengthMismatch {
                field: "fluid fields block",
                got: data.len(),
                expected: FLUID_COMPONENTS * n,
            });
        }
        Ok(Self { n, data })
    }
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.n
    }
    /// Component `c` (0..3) of the gas velocity per cell (m/s).
    pub fn u_g(&self, c: usize) -> &'a [f64] {
        assert!(c < 3, "u_g component {c} out of range 0..3");
        &self.data[c * self.n..(c + 1) * self.n]
    }
    /// Component `c` (0..3) of the pressure gradient per cell (Pa/m).
    pub fn grad_p(&self, c: usize) -> &'a [f64] {
        assert!(c < 3, "grad_p component {c} out of range 0..3");
        &self.data[(3 + c) * self.n..(4 + c) * self.n]
    }
}
