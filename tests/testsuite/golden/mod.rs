//! Golden tests: features, metrics and classical models against independent reference
//! implementations (numpy / scipy, scikit-learn, hmmlearn, aeon).

mod features;
mod metrics;
mod minirocket;
mod mixture;
mod pnn;
mod svm;
