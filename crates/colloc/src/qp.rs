//! The convex subproblem as Clarabel data, built once per QP structure (see
//! [`crate::transcription::cache`]) and updated in place.
//!
//! Sparsity is fixed at construction: entries are registered as *slots* `(row, col)` in a fixed
//! order, sorted once into CSC, and every SCP iteration writes slot values (structural zeros
//! included) and calls `update_P/q/A/b`. Presolve is off, zeros are never dropped and
//! equilibration is off (Clarabel re-applies the set-up equilibration on update; with columns that
//! are zero for one gait phase and not for the next, a frozen equilibration would mislead), so
//! every update is accepted.
#![allow(non_snake_case)]

use crate::settings::ScpSettings;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Sparse pattern builder: `push(row, col)` returns a slot id.
#[derive(Debug, Default, Clone)]
pub(crate) struct Pattern {
    rows: Vec<usize>,
    cols: Vec<usize>,
}

impl Pattern {
    pub(crate) fn push(&mut self, row: usize, col: usize) -> usize {
        self.rows.push(row);
        self.cols.push(col);
        self.rows.len() - 1
    }

    pub(crate) fn len(&self) -> usize {
        self.rows.len()
    }

    /// CSC arrays and the slot → nz position map.
    fn compress(&self, m: usize, n: usize) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&s| (self.cols[s], self.rows[s]));
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::with_capacity(self.len());
        let mut pos = vec![0usize; self.len()];
        for (nz, &s) in order.iter().enumerate() {
            colptr[self.cols[s] + 1] += 1;
            rowval.push(self.rows[s]);
            pos[s] = nz;
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        debug_assert!(self.rows.iter().all(|&r| r < m));
        // duplicates would break the update mapping
        for w in order.windows(2) {
            assert!(
                (self.cols[w[0]], self.rows[w[0]]) != (self.cols[w[1]], self.rows[w[1]]),
                "duplicate QP entry"
            );
        }
        (colptr, rowval, pos)
    }
}

/// Clarabel options used by the transcription.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QpOptions {
    pub max_iter: u32,
    pub tol: f64,
    pub refinement: bool,
}

impl QpOptions {
    /// The QP options of an SCP: `qp_max_iter`, `qp_tol`, `qp_refinement`.
    pub(crate) fn of(scp: &ScpSettings) -> Self {
        Self { max_iter: scp.qp_max_iter, tol: scp.qp_tol, refinement: scp.qp_refinement }
    }
}

/// Clarabel problem data with a fixed pattern and in-place value updates.
pub(crate) struct QpData {
    pub n: usize,
    pub m: usize,
    /// Values of A by slot.
    pub a_slot: Vec<f64>,
    a_pos: Vec<usize>,
    a_nz: Vec<f64>,
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    /// Diagonal of P for the first `p_len` variables.
    pub p_diag: Vec<f64>,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
}

/// Outcome of one QP solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct QpResult {
    pub status: SolverStatus,
    pub iterations: u32,
}

impl QpData {
    pub(crate) fn new(
        n: usize,
        m: usize,
        pattern: &Pattern,
        p_len: usize,
        cones: Vec<SupportedConeT<f64>>,
        opts: QpOptions,
    ) -> Self {
        let QpOptions { max_iter, tol, refinement } = opts;
        let (a_colptr, a_rowval, a_pos) = pattern.compress(m, n);
        let nnz = pattern.len();
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(false)
            .max_iter(max_iter)
            .tol_feas(tol)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .iterative_refinement_enable(refinement)
            .build()
            .expect("static Clarabel settings are valid");
        Self {
            n,
            m,
            a_slot: vec![0.0; nnz],
            a_pos,
            a_nz: vec![0.0; nnz],
            a_colptr,
            a_rowval,
            p_diag: vec![0.0; p_len],
            q: vec![0.0; n],
            b: vec![0.0; m],
            cones,
            settings,
            solver: None,
        }
    }

    /// A 1 × 1 problem with no entries: the stand-in for a structure not yet built.
    pub(crate) fn placeholder(opts: QpOptions) -> Self {
        Self::new(1, 1, &Pattern::default(), 0, vec![], opts)
    }

    fn p_csc(&self) -> CscMatrix<f64> {
        let p_len = self.p_diag.len();
        let mut colptr = Vec::with_capacity(self.n + 1);
        let mut rowval = Vec::with_capacity(p_len);
        colptr.push(0);
        for j in 0..self.n {
            if j < p_len {
                rowval.push(j);
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(self.n, self.n, colptr, rowval, self.p_diag.clone())
    }

    /// Sets Clarabel's feasibility and gap tolerances (`tol_feas`, `tol_gap_abs`, `tol_gap_rel`)
    /// for the next solves. A no-op when unchanged; a change on a built solver goes through
    /// `update_settings` (one settings clone, so it allocates: call it on mode switches, not per
    /// solve).
    pub(crate) fn set_tol(&mut self, tol: f64) {
        if self.settings.tol_feas == tol
            && self.settings.tol_gap_abs == tol
            && self.settings.tol_gap_rel == tol
        {
            return;
        }
        self.settings.tol_feas = tol;
        self.settings.tol_gap_abs = tol;
        self.settings.tol_gap_rel = tol;
        if let Some(s) = self.solver.as_mut() {
            // only mutable tolerance fields differ, so the update is always accepted; if it were
            // not, the next solve rebuilds the solver with the new settings
            if s.update_settings(self.settings.clone()).is_err() {
                self.solver = None;
            }
        }
    }

    /// Pushes the current values into Clarabel (building the solver on first use) and solves.
    /// Never panics on numerical trouble: a set-up or update failure is reported as
    /// `SolverStatus::NumericalError`.
    pub(crate) fn solve(&mut self) -> QpResult {
        for (s, &p) in self.a_pos.iter().enumerate() {
            self.a_nz[p] = self.a_slot[s];
        }
        if self.solver.is_none() {
            if !self.build_solver() {
                return QpResult { status: SolverStatus::NumericalError, iterations: 0 };
            }
        } else if let Some(s) = self.solver.as_mut() {
            let ok = s.update_P(&self.p_diag).is_ok()
                && s.update_q(&self.q).is_ok()
                && s.update_A(&self.a_nz).is_ok()
                && s.update_b(&self.b).is_ok();
            if !ok {
                return QpResult { status: SolverStatus::NumericalError, iterations: 0 };
            }
        }
        match self.solver.as_mut() {
            Some(s) => {
                s.solve();
                QpResult { status: s.solution.status, iterations: s.solution.iterations }
            }
            None => QpResult { status: SolverStatus::NumericalError, iterations: 0 },
        }
    }

    /// Builds the Clarabel solver (KKT pattern, ordering, symbolic factorisation, workspaces)
    /// from the current values unless it exists; later solves only update values. Returns false
    /// if Clarabel refuses the data.
    pub(crate) fn build_solver(&mut self) -> bool {
        if self.solver.is_some() {
            return true;
        }
        let P = self.p_csc();
        let A =
            CscMatrix::new(self.m, self.n, self.a_colptr.clone(), self.a_rowval.clone(), self.a_nz.clone());
        match DefaultSolver::new(&P, &self.q, &A, &self.b, &self.cones, self.settings.clone()) {
            Ok(s) => {
                self.solver = Some(s);
                true
            }
            Err(_) => false,
        }
    }

    #[cfg(test)]
    pub(crate) fn pattern(&self) -> (&[usize], &[usize]) {
        (&self.a_colptr, &self.a_rowval)
    }

    /// Primal solution of the last solve (length n), empty before the first.
    pub(crate) fn x(&self) -> &[f64] {
        match &self.solver {
            Some(s) => &s.solution.x,
            None => &[],
        }
    }
}
