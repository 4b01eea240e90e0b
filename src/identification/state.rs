//! Saving and restoring the identifier (FMU state): `Clone` and serde for [`Identifier`],
//! with everything that decides the next result (window ring buffer, Gram matrix as updated,
//! current predictor and gate counters, pivot order of the last factorization) and nothing
//! else (the workspaces are rebuilt), so a restored identifier continues bit for bit.

use faer::Mat;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::gate::GatedPredictor;
use super::window::DataWindow;
use super::{IdentificationConfig, Identifier, Predictor, SolverWorkspace};

/// serde for `faer::Mat<f64>`: (rows, cols, column-major entries).
pub(super) mod mat {
    use super::*;

    pub fn serialize<S: Serializer>(m: &Mat<f64>, s: S) -> Result<S::Ok, S::Error> {
        let data: Vec<f64> = (0..m.ncols()).flat_map(|c| m.col_as_slice(c).iter().copied()).collect();
        (m.nrows(), m.ncols(), data).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Mat<f64>, D::Error> {
        let (rows, cols, data): (usize, usize, Vec<f64>) = Deserialize::deserialize(d)?;
        if rows.checked_mul(cols) != Some(data.len()) {
            return Err(serde::de::Error::custom("matrix data does not match its shape"));
        }
        Ok(Mat::from_fn(rows, cols, |r, c| data[c * rows + r]))
    }
}

#[derive(Serialize)]
struct StateRef<'a> {
    config: &'a IdentificationConfig,
    window: &'a DataWindow,
    gated: &'a GatedPredictor,
    perm: Option<&'a [usize]>,
}

#[derive(Deserialize)]
struct StateOwned {
    config: IdentificationConfig,
    window: DataWindow,
    gated: GatedPredictor,
    perm: Option<Vec<usize>>,
}

impl Serialize for Identifier {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        StateRef { config: &self.config, window: &self.window, gated: &self.gated, perm: self.solver.pivot_order() }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Identifier {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let st = StateOwned::deserialize(d)?;
        Identifier::restore(st.config, st.window, st.gated, st.perm.as_deref()).map_err(serde::de::Error::custom)
    }
}

impl Clone for Identifier {
    fn clone(&self) -> Self {
        Identifier::restore(self.config.clone(), self.window.clone(), self.gated.clone(), self.solver.pivot_order())
            .expect("a live identifier is consistent")
    }
}

impl Identifier {
    /// Reassemble an identifier from saved parts, checking that they fit together.
    fn restore(
        config: IdentificationConfig,
        window: DataWindow,
        gated: GatedPredictor,
        perm: Option<&[usize]>,
    ) -> Result<Self, String> {
        config.validate().map_err(|e| e.to_string())?;
        window.check_consistent(&config)?;
        gated.check_consistent(&config)?;
        let mut solver = SolverWorkspace::new(&config);
        if let Some(p) = perm {
            solver.set_pivot_order(p)?;
        }
        Ok(Identifier { candidate: Predictor::zeros(config.joints, config.horizon), config, window, solver, gated })
    }
}

impl std::fmt::Debug for Identifier {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Identifier")
            .field("config", &self.config)
            .field("samples", &self.window.len())
            .field("last_rank", &self.gated.last_rank())
            .field("has_predictor", &self.gated.current().is_some())
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::random_record;
    use super::super::{IdentificationConfig, Identifier};

    /// Save after some refreshes, continue, restore (clone and postcard): identical bits.
    #[test]
    fn restored_identifier_continues_bit_for_bit() {
        let (n, i, j) = (2, 4, 60);
        let mut config = IdentificationConfig::new(n, i, j);
        config.rebuild_period = 37;
        let rec = random_record(n, 400, 0.3, 5);
        let sample = |k: usize| (&rec.tau[k * n..(k + 1) * n], &rec.y[k * 3 * n..(k + 1) * 3 * n]);
        let mut id = Identifier::new(config).unwrap();
        for k in 0..150 {
            let (t, y) = sample(k);
            id.push(t, y).unwrap();
            if id.window().is_full() {
                id.refresh().unwrap();
            }
        }
        let bytes = postcard::to_stdvec(&id).unwrap();
        let run = |id: &mut Identifier| {
            let mut out = Vec::new();
            for k in 150..400 {
                let (t, y) = sample(k);
                id.push(t, y).unwrap();
                out.push(id.refresh().unwrap().rank());
                let mut pred = [0.0; 6];
                id.predict_next(t, &mut pred).unwrap();
                out.extend(pred.iter().map(|x| x.to_bits() as usize));
            }
            out
        };
        let mut cloned = id.clone();
        let mut restored: Identifier = postcard::from_bytes(&bytes).unwrap();
        let first = run(&mut id);
        assert_eq!(run(&mut cloned), first);
        assert_eq!(run(&mut restored), first);
    }

    #[test]
    fn inconsistent_state_is_refused() {
        let id = Identifier::new(IdentificationConfig::new(2, 3, 20)).unwrap();
        let mut bytes = postcard::to_stdvec(&id).unwrap();
        // The first field is the configuration's joints (a varint): 2 -> 3 breaks every size.
        assert_eq!(bytes[0], 2);
        bytes[0] = 3;
        assert!(postcard::from_bytes::<Identifier>(&bytes).is_err());
    }
}
