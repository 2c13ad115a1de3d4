//! # terrabench-models
//!
//! Feature extractors and classifiers: the stage after windows. This crate is the home of
//! the moments, FFT-band and spectrogram features, the SVM / PNN / FMM / HMM baselines and
//! the burn networks; they arrive with the classical-baselines and neural-models issues.
