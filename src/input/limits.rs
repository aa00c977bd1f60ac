//! The physical bounds of the values spinaxis accepts from an operator, named once (the
//! OpenAPI schemas and the checks of [`super::check`] state the same numbers).

/// Fastest spin rate W accepted (rpm). Spin-stabilised satellites spin at tens of
/// rpm (SCD1 ~ 35–90 rpm); 1000 rpm is far beyond any structure's centrifugal limit and
/// keeps every derived statistic finite.
pub const MAX_SPIN_RATE_RPM: f64 = 1000.0;
/// Slowest spin rate W accepted (rpm). The spin-averaged dynamics every model uses needs
/// W far above the orbital rate (a low orbit's is ~0.0105 rpm, one turn in 95 min); ten
/// times it is the least a spin-stabilised satellite's record can be. A slower W is a
/// unit slip (rad/s or Hz for rpm) or no spinner, and a W of 1e-300 rpm would stop the
/// engine later with no row to name.
pub const MIN_SPIN_RATE_RPM: f64 = 0.1;
/// Largest principal moment of inertia accepted (kg·m²); the International Space Station
/// is ~1e8, a spin-stabilised satellite 10–1e4.
pub const MAX_INERTIA_KG_M2: f64 = 1e8;
/// Smallest principal moment of inertia accepted (kg·m²): a 1U CubeSat (1.3 kg, 0.1 m
/// cube, m a²/6) is ~2e-3.
pub const MIN_INERTIA_KG_M2: f64 = 1e-3;
/// The strongest geomagnetic field any orbit meets (T): ~67 µT at the Earth's surface
/// near the south magnetic pole (IGRF-14), more than at any orbital altitude.
pub const MAX_GEOMAGNETIC_FIELD_T: f64 = 6.7e-5;
/// Shortest eddy-current spin-down time accepted (s). The eddy torque P B × (B × ω)
/// (seed 000 eq. 09) damps the spin at the rate P B²/I; its time constant
/// I_min / (P B_max²) is months for SCD1 and SCD2 (10.67 kg·m² / (217.8 m⁴/Ω ·
/// (67 µT)²) ≈ 126 days). A satellite that it would de-spin within a day is no spinner,
/// and its attitude equations are stiff: the integrators' steps collapse.
pub const MIN_EDDY_SPIN_DOWN_S: f64 = 86_400.0;
/// Largest mass accepted (kg).
pub const MAX_MASS_KG: f64 = 1e6;
/// Largest component of the static margin vector accepted (m).
pub const MAX_STATIC_MARGIN_M: f64 = 100.0;
/// Largest drag reference cross-section accepted (m²).
pub const MAX_CROSS_SECTION_M2: f64 = 1e4;
/// Largest drag coefficient accepted (free-molecular flow gives 2–4).
pub const MAX_DRAG_COEFFICIENT: f64 = 10.0;
/// Largest eddy-current coefficient P accepted (m⁴/Ω); SCD1's is 217.8 and SCD2's
/// 326.68 (seed 000 Table 01, ERRATA 6).
pub const MAX_EDDY_COEFFICIENT_M4_OHM: f64 = 1e5;
/// Largest semi-major axis accepted (m): a bit past the Moon's distance.
pub const MAX_SEMI_MAJOR_AXIS_M: f64 = 1e9;
/// Largest NORAD catalogue number accepted (nine digits).
pub const MAX_NORAD_ID: u32 = 999_999_999;
pub use crate::space_weather::{MAX_F107_SFU, MAX_KP};
