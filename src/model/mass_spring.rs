//! PLACEHOLDER: the mass–spring–mass model of a tyre on its rim (paper Eq. 22), built with the plate.
