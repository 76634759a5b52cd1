//! Gaussian-process disturbance model (issue 3): allocation-free prediction.
