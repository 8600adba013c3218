//! Models fitted to a dataset, kept for the life of the process: the points of a sweep
//! that plan from one dataset fit its model once, not once a point (the learned metric
//! ~0.3 s, ReDUCE's forest ~1 s on the step climb's 600 problems). Fitting is a pure
//! function of the dataset and the settings, so a kept model is the one a fresh fit
//! gives, bit for bit; a dataset that differs in anything is fitted anew.

use super::Dataset;
use std::sync::{Arc, Mutex};

/// How many fitted models are kept (the oldest dropped first).
const KEPT: usize = 4;

/// The models of one kind, by the dataset and settings they were fitted to.
pub(crate) struct Kept<S, M> {
    models: Mutex<Vec<(Dataset, S, Arc<M>)>>,
}

impl<S: PartialEq + Clone, M> Kept<S, M> {
    pub(crate) const fn new() -> Self {
        Kept { models: Mutex::new(Vec::new()) }
    }

    /// The model fitted to `data` with `settings`: the kept one, or `fit`'s (kept if it
    /// fits). Held under the lock while it fits, so that threads asking for the same
    /// model fit it once.
    pub(crate) fn get<E>(&self, data: &Dataset, settings: &S, fit: impl FnOnce() -> Result<M, E>) -> Result<Arc<M>, E> {
        let mut models = self.models.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, _, m)) = models.iter().find(|(d, s, _)| s == settings && d == data) {
            return Ok(m.clone());
        }
        let m = Arc::new(fit()?);
        if models.len() == KEPT {
            models.remove(0);
        }
        models.push((data.clone(), settings.clone(), m.clone()));
        Ok(m)
    }
}
