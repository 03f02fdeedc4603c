//! Wall materials: Table 6.1 of the thesis plus the few properties the thesis
//! describes only in words (opacity, visibility angle, diffuse level, laser).
//!
//! Interpretation of Table 6.1 (see docs/simulator.md): both columns are
//! readings of the mean range profile relative to the reference reflector's
//! reading, in the thesis's setup (sample 3 m, reflector 5 m). "Reflectivity" is
//! the reading at the sample's range; with no sample ("air") it is −5.963 dB,
//! i.e. background, and a random-phase background adds in power, so the
//! physical echo of a material is `sqrt(10^(refl/10) − 10^(air/10))`.
//! "Transmittance" is the reflector's reading with the sample relative to
//! without: the two-way factor, so the one-way amplitude factor is 10^(T/40).

use crate::error::SimError;
use serde::Deserialize;

/// A resolved material (all fields known).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// One-way transmittance (amplitude dB, Table 6.1).
    pub transmittance_db: f64,
    /// Reading at 3 m relative to the reference reflector at 5 m (dB, Table 6.1).
    pub reflectivity_db: f64,
    /// Full −3 dB visibility angle of the wall's return vs. incidence (deg), thesis 6.2.2.
    pub visibility_deg: f64,
    /// Diffuse power relative to the perpendicular specular return (dB); None = no diffuse part.
    pub diffuse_db: Option<f64>,
    /// Blocks everything behind it (brick, YTONG, concrete, metal).
    pub opaque: bool,
    /// Probability that a laser beam passes through (glass ≈ 0.9).
    pub laser_transparency: f64,
    /// Amplitude coefficient of a mirror (specular, forward) bounce for multipath.
    pub mirror_coefficient: f64,
}

/// Optional fields of a scene `materials:` entry (new material or override).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub transmittance_db: Option<f64>,
    pub reflectivity_db: Option<f64>,
    pub visibility_deg: Option<f64>,
    pub diffuse_db: Option<f64>,
    /// `true` also accepted as `none` diffuse when set to false.
    pub diffuse: Option<bool>,
    pub opaque: Option<bool>,
    pub laser_transparency: Option<f64>,
    pub mirror_coefficient: Option<f64>,
}

/// Reading of the "air" row of Table 6.1: the background at 3 m (dB).
pub const BACKGROUND_REFLECTIVITY_DB: f64 = -5.963;
/// A new material whose transmittance is below this is opaque unless told otherwise (dB).
pub const OPAQUE_BELOW_TRANSMITTANCE_DB: f64 = -6.0;
/// What a new material gets for the fields it leaves out: the thesis's usual
/// visibility angle, a brick-like diffuse part, opaque to the laser.
pub const DEFAULT_VISIBILITY_DEG: f64 = 26.0;
pub const DEFAULT_DIFFUSE_DB: f64 = -4.0;
pub const DEFAULT_LASER_TRANSPARENCY: f64 = 0.0;

/// One row of the built-in table; the fields are those of [`Material`].
struct BuiltinMaterial {
    name: &'static str,
    transmittance_db: f64,
    reflectivity_db: f64,
    visibility_deg: f64,
    diffuse_db: Option<f64>,
    opaque: bool,
    laser_transparency: f64,
    mirror_coefficient: f64,
}

/// Table 6.1 values where the thesis has them; concrete is brick-like, metal is
/// an opaque, very reflective, mirror-like aluminium.
const BUILTIN_MATERIALS: [BuiltinMaterial; 12] = [
    BuiltinMaterial {
        name: "air",
        transmittance_db: 0.0,
        reflectivity_db: -5.963,
        visibility_deg: 26.0,
        diffuse_db: None,
        opaque: false,
        laser_transparency: 1.0,
        mirror_coefficient: 0.0,
    },
    BuiltinMaterial {
        name: "paper",
        transmittance_db: -0.139,
        reflectivity_db: -5.742,
        visibility_deg: 26.0,
        diffuse_db: None,
        opaque: false,
        laser_transparency: 0.0,
        mirror_coefficient: 0.02,
    },
    BuiltinMaterial {
        name: "polystyrene",
        transmittance_db: -0.124,
        reflectivity_db: -5.993,
        visibility_deg: 26.0,
        diffuse_db: None,
        opaque: false,
        laser_transparency: 0.0,
        mirror_coefficient: 0.01,
    },
    BuiltinMaterial {
        name: "cloth",
        transmittance_db: -1.001,
        reflectivity_db: -4.331,
        visibility_deg: 26.0,
        diffuse_db: Some(-6.0),
        opaque: false,
        laser_transparency: 0.0,
        mirror_coefficient: 0.1,
    },
    BuiltinMaterial {
        name: "cardboard",
        transmittance_db: -2.779,
        reflectivity_db: -2.875,
        visibility_deg: 26.0,
        diffuse_db: Some(-8.0),
        opaque: false,
        laser_transparency: 0.0,
        mirror_coefficient: 0.2,
    },
    BuiltinMaterial {
        name: "glass",
        transmittance_db: -2.688,
        reflectivity_db: -2.768,
        visibility_deg: 18.0,
        diffuse_db: None,
        opaque: false,
        laser_transparency: 0.9,
        mirror_coefficient: 0.35,
    },
    BuiltinMaterial {
        name: "spruce",
        transmittance_db: -3.893,
        reflectivity_db: -5.073,
        visibility_deg: 26.0,
        diffuse_db: Some(-6.0),
        opaque: false,
        laser_transparency: 0.0,
        mirror_coefficient: 0.2,
    },
    BuiltinMaterial {
        name: "aluminium",
        transmittance_db: -6.370,
        reflectivity_db: -1.703,
        visibility_deg: 10.0,
        diffuse_db: None,
        opaque: true,
        laser_transparency: 0.0,
        mirror_coefficient: 0.9,
    },
    BuiltinMaterial {
        name: "ytong",
        transmittance_db: -6.530,
        reflectivity_db: -0.371,
        visibility_deg: 26.0,
        diffuse_db: Some(-4.0),
        opaque: true,
        laser_transparency: 0.0,
        mirror_coefficient: 0.45,
    },
    BuiltinMaterial {
        name: "brick",
        transmittance_db: -8.347,
        reflectivity_db: -0.558,
        visibility_deg: 26.0,
        diffuse_db: Some(-4.0),
        opaque: true,
        laser_transparency: 0.0,
        mirror_coefficient: 0.45,
    },
    BuiltinMaterial {
        name: "concrete",
        transmittance_db: -10.0,
        reflectivity_db: -0.5,
        visibility_deg: 26.0,
        diffuse_db: Some(-4.0),
        opaque: true,
        laser_transparency: 0.0,
        mirror_coefficient: 0.5,
    },
    BuiltinMaterial {
        name: "metal",
        transmittance_db: -40.0,
        reflectivity_db: -0.2,
        visibility_deg: 8.0,
        diffuse_db: None,
        opaque: true,
        laser_transparency: 0.0,
        mirror_coefficient: 0.95,
    },
];

impl From<&BuiltinMaterial> for Material {
    fn from(b: &BuiltinMaterial) -> Material {
        Material {
            name: b.name.to_string(),
            transmittance_db: b.transmittance_db,
            reflectivity_db: b.reflectivity_db,
            visibility_deg: b.visibility_deg,
            diffuse_db: b.diffuse_db,
            opaque: b.opaque,
            laser_transparency: b.laser_transparency,
            mirror_coefficient: b.mirror_coefficient,
        }
    }
}

/// The built-in materials, in table order (the order of "known: ..." in messages).
pub fn builtin_materials() -> Vec<Material> {
    BUILTIN_MATERIALS.iter().map(Material::from).collect()
}

impl Material {
    /// Builds a material from a scene entry, starting from `base` when it overrides one.
    /// Errors name the missing or bad field (relative to the entry).
    pub fn from_spec(name: &str, spec: &MaterialSpec, base: Option<&Material>) -> Result<Material, SimError> {
        let need = |v: Option<f64>, b: Option<f64>, field: &str| -> Result<f64, SimError> {
            v.or(b).ok_or_else(|| SimError::field(field, "missing (expected a number of dB)"))
        };
        let transmittance_db = need(spec.transmittance_db, base.map(|b| b.transmittance_db), "transmittance_db")?;
        let reflectivity_db = need(spec.reflectivity_db, base.map(|b| b.reflectivity_db), "reflectivity_db")?;
        let visibility_deg = spec.visibility_deg.or(base.map(|b| b.visibility_deg)).unwrap_or(DEFAULT_VISIBILITY_DEG);
        let diffuse_db = match (spec.diffuse, spec.diffuse_db) {
            (Some(false), _) => None,
            (_, Some(d)) => Some(d),
            _ => base.map(|b| b.diffuse_db).unwrap_or(Some(DEFAULT_DIFFUSE_DB)),
        };
        let opaque = spec.opaque.or(base.map(|b| b.opaque)).unwrap_or(transmittance_db < OPAQUE_BELOW_TRANSMITTANCE_DB);
        let laser_transparency =
            spec.laser_transparency.or(base.map(|b| b.laser_transparency)).unwrap_or(DEFAULT_LASER_TRANSPARENCY);
        let out = Material {
            name: name.to_string(),
            transmittance_db,
            reflectivity_db,
            visibility_deg,
            diffuse_db,
            opaque,
            laser_transparency,
            mirror_coefficient: 0.0,
        };
        let mirror_coefficient = spec
            .mirror_coefficient
            .or(base.map(|b| b.mirror_coefficient))
            .unwrap_or_else(|| out.derived_mirror_coefficient());
        let out = Material { mirror_coefficient, ..out };
        out.check()?;
        Ok(out)
    }

    fn check(&self) -> Result<(), SimError> {
        let bad = |f: &str, v: f64, e: &str| Err(SimError::invalid(f, v, e));
        if !(self.transmittance_db.is_finite() && self.transmittance_db <= 0.0) {
            return bad("transmittance_db", self.transmittance_db, "a number of dB ≤ 0");
        }
        if !(self.reflectivity_db.is_finite() && self.reflectivity_db <= 20.0) {
            return bad("reflectivity_db", self.reflectivity_db, "a number of dB ≤ 20");
        }
        if !(self.visibility_deg > 0.0 && self.visibility_deg <= 180.0) {
            return bad("visibility_deg", self.visibility_deg, "an angle in (0, 180] degrees");
        }
        if let Some(d) = self.diffuse_db {
            if !(d.is_finite() && d < 0.0) {
                return bad("diffuse_db", d, "a negative number of dB");
            }
        }
        if !(0.0..=1.0).contains(&self.laser_transparency) {
            return bad("laser_transparency", self.laser_transparency, "a probability in 0..=1");
        }
        if !(0.0..=1.0).contains(&self.mirror_coefficient) {
            return bad("mirror_coefficient", self.mirror_coefficient, "an amplitude coefficient in 0..=1");
        }
        Ok(())
    }

    /// Physical echo amplitude relative to the reference reflector, both in the
    /// Table 6.1 setup (sample 3 m, reflector 5 m): the excess over background.
    /// Power excess over the background (a random-phase background adds in power).
    pub fn echo_amplitude_ratio(&self) -> f64 {
        (10f64.powf(self.reflectivity_db / 10.0) - 10f64.powf(BACKGROUND_REFLECTIVITY_DB / 10.0)).max(0.0).sqrt()
    }

    /// One-way transmitted amplitude factor: Table 6.1 measures the two-way
    /// factor (reflector reading with / without the sample).
    pub fn transmittance_amplitude(&self) -> f64 {
        if self.opaque {
            0.0
        } else {
            10f64.powf(self.transmittance_db / 40.0)
        }
    }

    /// Diffuse power relative to the perpendicular specular return (linear).
    pub fn diffuse_power_ratio(&self) -> f64 {
        self.diffuse_db.map(|d| 10f64.powf(d / 10.0)).unwrap_or(0.0)
    }

    /// For user materials without `mirror_coefficient`: the echo relative to a
    /// perfect (0 dB) reflector, a rough stand-in for the Fresnel coefficient.
    fn derived_mirror_coefficient(&self) -> f64 {
        let perfect = (1.0 - 10f64.powf(BACKGROUND_REFLECTIVITY_DB / 10.0)).sqrt();
        (self.echo_amplitude_ratio() / perfect).clamp(0.0, 1.0) * 0.5
    }
}

/// Names of a list of materials, for error messages.
pub fn known_names(ms: &[Material]) -> String {
    ms.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_6_1_is_built_in_and_ordered_sensibly() {
        let ms = builtin_materials();
        let get = |n: &str| ms.iter().find(|m| m.name == n).unwrap().clone();
        assert_eq!(get("air").echo_amplitude_ratio(), 0.0);
        assert!(get("glass").echo_amplitude_ratio() > get("spruce").echo_amplitude_ratio());
        assert!(get("brick").echo_amplitude_ratio() > get("glass").echo_amplitude_ratio());
        assert!(get("brick").opaque && get("ytong").opaque && !get("glass").opaque);
        assert!((get("glass").transmittance_db + 2.688).abs() < 1e-12);
        assert_eq!(ms.len(), 12);
    }
}
