/// Receives a solver's progress once per iteration, so that convergence
/// history comes from the caller, not from print statements.
pub trait Observer<Record> {
    /// Called after iteration `iteration` (0-based) with the solver's record.
    fn observe(&mut self, iteration: usize, record: &Record);
}

/// Discards everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl<R> Observer<R> for NoObserver {
    fn observe(&mut self, _iteration: usize, _record: &R) {}
}

/// Keeps every record, in order.
#[derive(Clone, Debug)]
pub struct History<R>(pub Vec<R>);

impl<R> Default for History<R> {
    fn default() -> Self {
        History(Vec::new())
    }
}

impl<R: Clone> Observer<R> for History<R> {
    fn observe(&mut self, _iteration: usize, record: &R) {
        self.0.push(record.clone());
    }
}
