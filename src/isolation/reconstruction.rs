//! Allocation reconstruction (Remark 4, eq. 34) and sequential faults (Remark 5).
//!
//! ## What `α` means for a second fault
//! After a fault of rotor `i` is declared with `α̂₁`, the model becomes `Â = A Λ̂` with
//! `Λ̂ = diag(1, …, α̂₁, …, 1)`. The controller allocates with `Â⁺`, so the commanded
//! effect `W̄` changes, and the isolator is rebuilt on `Â`. If rotor `j` then fails with
//! factor `β` (relative to what the model already assumes), the true wrench is
//! `χ = A Λ₁ Λ_j(β) W̄ = Â Λ_j(β) W̄`: exactly the single-fault situation of Theorem 1
//! for the matrix `Â`. So **the `α̂` the isolator returns on `Â` is relative to the
//! current model**, and the fault factor of rotor `k` with respect to the healthy
//! airframe is the product of all the relative factors declared for it
//! ([`FaultModel::factors`]). `j = i` (a rotor degrading further) is allowed.
//!
//! A rotor reconstructed with factor 0 has a zero column in `Â`; it cannot fail again,
//! and it makes `Â` fail eq. (14) (a zero column is "parallel" to every column). Whether a
//! *further* fault is isolable is therefore decided on the living rotors only: the
//! submatrix of `Â` without its dead columns must satisfy the checker
//! (`proofs/isolation_sequential_faults.md`). When it does not, or when `rank(Â) < 4`,
//! [`FaultModel::isolator`] refuses and says why.
//!
//! Only the declared rotor's factor is changed: the other entries of the `Λ̂` of eq. (34)
//! computed from `Ŵ* = Λ̂ W̄` are `1` up to noise, and acting on them would spread noise
//! over every column.

use crate::allocation::assumptions::{self, AssumptionReport};
use crate::allocation::AllocationError;
use crate::allocation::AllocationMatrix;

use super::{IsolationError, Isolator, IsolatorSettings};

/// The reconstructed allocation `Â = A Λ̂` (eq. 34) after the faults declared so far.
#[derive(Debug, Clone)]
pub struct FaultModel {
    healthy: AllocationMatrix,
    factors: Vec<f64>,
    current: AllocationMatrix,
    pseudo_inverse_rows: Vec<[f64; 4]>,
    report: AssumptionReport,
    living_report: AssumptionReport,
}

impl FaultModel {
    /// The healthy model: `Λ̂ = I`, `Â = A`.
    pub fn new(a: &AllocationMatrix) -> Result<Self, IsolationError> {
        Self::with_factors(a, &vec![1.0; a.rotor_count()])
    }

    /// `Â = A diag(factors)` (eq. 34); each factor must lie in `[0, 1]`.
    pub fn with_factors(a: &AllocationMatrix, factors: &[f64]) -> Result<Self, IsolationError> {
        let n = a.rotor_count();
        if factors.len() != n {
            return Err(AllocationError::Length { what: "fault factors", expected: n, got: factors.len() }.into());
        }
        if let Some((rotor, &alpha)) = factors.iter().enumerate().find(|(_, f)| !(0.0..=1.0).contains(*f)) {
            return Err(IsolationError::AlphaOutOfRange { rotor, alpha });
        }
        let current = a.with_fault_factors(factors);
        let pseudo_inverse_rows = current.factorize()?.pseudo_inverse_rows();
        let report = assumptions::check(&current)?;
        let living: Vec<[f64; 4]> = (0..n).filter(|&k| factors[k] > 0.0).map(|k| current.column(k)).collect();
        let living_report = if living.is_empty() {
            // Every rotor dead: check the zero matrix of one column, which is not isolable.
            assumptions::check(&AllocationMatrix::from_columns([[0.0; 4]]))?
        } else {
            // Checked on the living columns, numbered back as the airframe's rotors.
            let index: Vec<usize> = (0..n).filter(|&k| factors[k] > 0.0).collect();
            let mut r = assumptions::check(&AllocationMatrix::from_columns(living))?;
            let pair = |[i, j]: [usize; 2]| [index[i], index[j]];
            r.parallel_pairs = r.parallel_pairs.into_iter().map(pair).collect();
            r.rank_deficient_row_deletions = r.rank_deficient_row_deletions.into_iter().map(pair).collect();
            r.zero_columns = r.zero_columns.into_iter().map(|i| index[i]).collect();
            r.margins.pairwise_worst = r.margins.pairwise_worst.map(pair);
            r.margins.row_deletion_worst = r.margins.row_deletion_worst.map(pair);
            r
        };
        Ok(FaultModel {
            healthy: a.clone(),
            factors: factors.to_vec(),
            current,
            pseudo_inverse_rows,
            report,
            living_report,
        })
    }

    /// Declare that `rotor` (0-based) kept the fraction `alpha` of what the current model
    /// assumes (the isolator's `α̂` on `Â`): the factor becomes `factors[rotor] · alpha`.
    /// `alpha` outside `[0, 1]` is not acted on (§4.1): an error, and the model is unchanged.
    /// Refactorises `Â` and re-runs the checker: allocates, once per declared fault.
    pub fn apply(&mut self, rotor: usize, alpha: f64) -> Result<(), IsolationError> {
        let n = self.factors.len();
        if rotor >= n {
            return Err(IsolationError::RotorOutOfRange { rotor, rotors: n });
        }
        if !(0.0..=1.0).contains(&alpha) {
            return Err(IsolationError::AlphaOutOfRange { rotor, alpha });
        }
        let mut factors = self.factors.clone();
        factors[rotor] *= alpha;
        *self = FaultModel::with_factors(&self.healthy, &factors)?;
        Ok(())
    }

    /// The healthy allocation matrix `A`.
    pub fn healthy(&self) -> &AllocationMatrix {
        &self.healthy
    }

    /// The cumulative fault factors: the diagonal of `Λ̂`, relative to the healthy airframe.
    pub fn factors(&self) -> &[f64] {
        &self.factors
    }

    /// `Â = A Λ̂` (eq. 34).
    pub fn matrix(&self) -> &AllocationMatrix {
        &self.current
    }

    /// `Â⁺` as `n` rows of 4: the reconstructed allocation `W̄ = Â⁺(τ̄, T̄)`. For a dead
    /// rotor the row is zero (its column of `Â` is zero), so it is never commanded.
    pub fn pseudo_inverse_rows(&self) -> &[[f64; 4]] {
        &self.pseudo_inverse_rows
    }

    /// The assumption checker on `Â` itself.
    pub fn report(&self) -> &AssumptionReport {
        &self.report
    }

    /// The checker on the living rotors of `Â` (those with factor `> 0`); its rotor
    /// numbers are the airframe's (0-based), as everywhere in the library, though only
    /// living rotors appear in it (`rotors` counts the living ones).
    pub fn living_report(&self) -> &AssumptionReport {
        &self.living_report
    }

    /// 0-based rotors with factor `> 0`.
    pub fn living(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.factors.len()).filter(|&k| self.factors[k] > 0.0)
    }

    /// Whether a further single fault among the living rotors is isolable from an exact
    /// wrench (Theorem 1 on `Â` restricted to the living rotors; Remark 5).
    pub fn further_fault_isolable(&self) -> bool {
        self.living_report.isolable
    }

    /// The isolator on `Â`, with `settings`: refused with [`IsolationError::NotIsolable`]
    /// when a further fault would not be isolable, and with
    /// [`IsolationError::NotSurjective`] when `rank(Â) < 4`.
    pub fn isolator(&self, settings: IsolatorSettings) -> Result<Isolator, IsolationError> {
        if self.report.rank != 4 {
            return Err(IsolationError::NotSurjective { rank: self.report.rank });
        }
        if !self.further_fault_isolable() {
            return Err(IsolationError::NotIsolable { reason: self.not_isolable_reason() });
        }
        Isolator::with_settings(&self.current, settings)
    }

    fn not_isolable_reason(&self) -> String {
        let living: Vec<usize> = self.living().collect();
        let r = &self.living_report;
        if living.is_empty() {
            return "every rotor is dead".into();
        }
        if !r.surjective {
            return format!("the {} living rotors span a wrench space of rank {} < 4", living.len(), r.rank);
        }
        let pairs: Vec<String> = r.parallel_pairs.iter().map(|[a, b]| format!("({}, {})", a + 1, b + 1)).collect();
        format!("living rotors with parallel columns (eq. 14): {}", pairs.join(", "))
    }
}
