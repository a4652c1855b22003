//! PLACEHOLDER: batch identification across files (pressures), to be built.
