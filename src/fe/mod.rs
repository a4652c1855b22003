//! PLACEHOLDER: periodic (wave/cyclic) 3D finite-element tyre model, to be built.
