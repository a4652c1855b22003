//! PLACEHOLDER: replaced by the timoshenko model implementation.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::{MobilityModel, Mode, ModelKind, ModelOptions, Parameters};

/// PLACEHOLDER for the timoshenko model.
#[derive(Debug, Clone)]
pub struct TimoshenkoModel {
    parameters: Parameters,
}

impl TimoshenkoModel {
    /// Build from parameters by JSON key.
    pub fn from_parameters(parameters: &Parameters, _options: &ModelOptions) -> Result<Self> {
        let _ = parameters;
        Err(Error::Usage("the timoshenko model is not built yet".into()))
    }
}

impl MobilityModel for TimoshenkoModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Timoshenko
    }
    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        vec![Complex64::new(0.0, 0.0); frequency_hz.len()]
    }
    fn parameters(&self) -> Parameters {
        self.parameters.clone()
    }
    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
        self.parameters.insert(key.into(), value);
        Ok(())
    }
    fn validity_band_hz(&self) -> (f64, f64) {
        (0.0, f64::INFINITY)
    }
    fn modes(&self, _max_order: usize) -> Vec<Mode> {
        Vec::new()
    }
    fn clone_box(&self) -> Box<dyn MobilityModel> {
        Box::new(self.clone())
    }
}
