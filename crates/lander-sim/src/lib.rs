//! Lunar descent simulator.
