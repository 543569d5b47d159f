//! The SCP iterate: knot states and inputs of the current point and of the candidate the last QP
//! step proposes. Owned by the SCP loop ([`crate::scp`]); a transcription reads the current
//! point, writes the candidate, and the loop accepts it.

use hrom::{Input, State};

/// Which knots of an [`Iterate`] to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Point {
    /// The current iterate `(x, u)`.
    Current,
    /// The candidate `(cand_x, cand_u)` of the last QP solve.
    Candidate,
}

/// Knot states and inputs, HROM's full ones whatever the transcription (the torso one slaves
/// the legs, so a plan always has the same shape).
pub(crate) struct Iterate {
    /// Current knot states `x_k`.
    pub(crate) x: Vec<State>,
    /// Current knot inputs `u_k`.
    pub(crate) u: Vec<Input>,
    /// Candidate knot states (written by [`crate::transcription::Transcription::solve`]).
    pub(crate) cand_x: Vec<State>,
    /// Candidate knot inputs.
    pub(crate) cand_u: Vec<Input>,
}

impl Iterate {
    /// Zero knots, `n` of each (allocates 4 n vectors).
    pub(crate) fn new(n: usize) -> Self {
        Self {
            x: vec![State::zeros(); n],
            u: vec![Input::zeros(); n],
            cand_x: vec![State::zeros(); n],
            cand_u: vec![Input::zeros(); n],
        }
    }

    /// States and inputs of `point`.
    pub(crate) fn knots(&self, point: Point) -> (&[State], &[Input]) {
        match point {
            Point::Current => (&self.x, &self.u),
            Point::Candidate => (&self.cand_x, &self.cand_u),
        }
    }

    /// Makes the candidate the current iterate (a swap: no copy, no allocation).
    pub(crate) fn accept(&mut self) {
        std::mem::swap(&mut self.x, &mut self.cand_x);
        std::mem::swap(&mut self.u, &mut self.cand_u);
    }
}
