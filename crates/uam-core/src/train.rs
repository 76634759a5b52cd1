//! Gaussian-process training (issue 3): log marginal likelihood and gradient with faer.
