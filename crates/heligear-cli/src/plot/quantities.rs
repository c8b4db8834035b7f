//! What the figures call a run's quantities and the factors from its
//! columns to the units drawn, by the run's form: the one place the plots'
//! words depend on it. The column names themselves come from the layout.
//!
//! A physical run is drawn in ms, m/s², g, µm and mm/s; a dimensionless
//! one in its own units: time `τ = ω_n t`, displacements `δ` in units of
//! `b′`, accelerations `δ″ = d²δ/dτ²`, frequencies in mesh orders.

use super::*;
use heligear_core::Form;

/// A quantity as drawn: its axis label and the factor from the column's
/// unit to the drawn one.
pub(super) struct Drawn {
    pub(super) label: &'static str,
    pub(super) factor: f64,
}

/// The words and scales of a run's figures.
#[derive(Clone, Copy, Debug)]
pub(super) struct Quantities {
    pub(super) form: Form,
}

impl Quantities {
    pub(super) fn of(form: Form) -> Self {
        Quantities { form }
    }

    fn pick<T>(&self, physical: T, dimensionless: T) -> T {
        match self.form {
            Form::Physical => physical,
            Form::Dimensionless => dimensionless,
        }
    }

    /// The time axis of a time history, from the start of its window.
    pub(super) fn time_window(&self) -> Drawn {
        self.pick(
            Drawn {
                label: "time in window, t − t₀ (ms)",
                factor: 1e3,
            },
            Drawn {
                label: "time in window, τ − τ₀ (τ = ω_n t)",
                factor: 1.0,
            },
        )
    }

    /// The vertical axis of a channel's time history.
    pub(super) fn acceleration(&self) -> &'static str {
        self.pick("acceleration (m/s²)", "δ″ = d²δ/dτ²")
    }

    /// The vertical axis of a channel's spectrum.
    pub(super) fn amplitude(&self) -> &'static str {
        self.pick("amplitude (g)", "amplitude of δ″")
    }

    /// The title of a channel's panel.
    pub(super) fn channel_title(&self, map: &CoordinateMap, c: usize) -> String {
        match self.form {
            Form::Physical => map.channels[c].label.clone(),
            Form::Dimensionless => "δ″ of the torsional coordinate δ = (x − e)/b′".to_string(),
        }
    }

    /// What the panels of a figure of the channels show: `Acceleration`.
    pub(super) fn channels_heading(&self) -> &'static str {
        self.pick("Acceleration", "δ″")
    }

    /// The horizontal axis of a spectrum whose mesh order 1 is at `f`
    /// (in the spectrum's frequency column's unit).
    pub(super) fn mesh_order_axis(&self, f: f64) -> String {
        match self.form {
            Form::Physical => format!("frequency (mesh orders; order 1 = {} Hz)", sig(f, 4)),
            Form::Dimensionless => format!("frequency (mesh orders; order 1 = {} ω_n)", sig(f, 4)),
        }
    }

    /// Where `run.json` holds the base case's mesh frequency in the unit of
    /// the spectra's frequency column (Hz, or `Ω/ω_n`).
    pub(super) fn base_mesh_frequency_pointer(&self) -> &'static str {
        self.pick(
            "/parameters/derived/mesh_frequency_hz",
            "/parameters/nondimensional/omega",
        )
    }

    /// Mesh cycles per unit of the time column, from the mesh frequency in
    /// the spectrum's frequency column's unit (Hz, or `ω/ω_n`).
    pub(super) fn cycles_per_time_unit(&self, f: f64) -> f64 {
        self.pick(f, f / (2.0 * std::f64::consts::PI))
    }

    /// The title of the phase portrait.
    pub(super) fn phase_title(&self) -> &'static str {
        self.pick(
            "Phase portrait of the dynamic transmission error",
            "Phase portrait of the dynamic δ",
        )
    }

    /// The dynamic transmission error of the phase portrait, from the
    /// time series' column of that name (`dynamic_transmission_error_um`,
    /// `delta_dynamic`): the transmission error less its record mean.
    pub(super) fn transmission_error(&self) -> Drawn {
        self.pick(
            Drawn {
                label: "dynamic transmission error (µm)",
                factor: 1.0,
            },
            Drawn {
                label: "dynamic δ: δ less its mean",
                factor: 1.0,
            },
        )
    }

    /// Its rate of change, from the derivative against the time column.
    pub(super) fn transmission_error_rate(&self) -> Drawn {
        self.pick(
            Drawn {
                label: "its rate of change (mm/s)",
                factor: 1e-3,
            },
            Drawn {
                label: "its rate dδ/dτ",
                factor: 1.0,
            },
        )
    }

    /// The relative displacement `x` of the state tables.
    pub(super) fn state_displacement(&self) -> Drawn {
        self.pick(
            Drawn {
                label: "relative mesh displacement x (µm)",
                factor: 1e6,
            },
            Drawn {
                label: "relative displacement x/b′ = δ + ē",
                factor: 1.0,
            },
        )
    }

    /// Its velocity.
    pub(super) fn state_velocity(&self) -> Drawn {
        self.pick(
            Drawn {
                label: "its velocity x′ (mm/s)",
                factor: 1e3,
            },
            Drawn {
                label: "its rate dx/dτ",
                factor: 1.0,
            },
        )
    }

    /// The vertical axis of summary columns of one kind of measure of the
    /// accelerations: `RMS` and the like.
    pub(super) fn measure(&self, kind: Measured) -> &'static str {
        match (self.form, kind) {
            (Form::Physical, Measured::Rms) => "RMS acceleration (g)",
            (Form::Physical, Measured::Peak) => "peak acceleration (g)",
            (Form::Physical, Measured::Mesh) => "amplitude at the mesh harmonic (g)",
            (Form::Physical, Measured::Shaft) => "amplitude at the shaft order or sideband (g)",
            (Form::Physical, Measured::Spectral) => "spectral amplitude (g)",
            (Form::Physical, Measured::Any) => "acceleration (g)",
            (Form::Dimensionless, Measured::Rms) => "RMS of δ″",
            (Form::Dimensionless, Measured::Peak) => "peak of δ″",
            (Form::Dimensionless, Measured::Mesh) => "amplitude of δ″ at the mesh harmonic",
            (Form::Dimensionless, Measured::Shaft) => {
                "amplitude of δ″ at the shaft order or sideband"
            }
            (Form::Dimensionless, Measured::Spectral) => "spectral amplitude of δ″",
            (Form::Dimensionless, Measured::Any) => "δ″",
        }
    }

    /// The title of the summary figure of every channel's RMS.
    pub(super) fn rms_title(&self) -> &'static str {
        self.pick("RMS accelerations", "RMS of δ″")
    }
}

/// The kinds of measure summary columns hold, for their axis label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Measured {
    /// RMS.
    Rms,
    /// Peak.
    Peak,
    /// Amplitudes at mesh harmonics.
    Mesh,
    /// Amplitudes at shaft orders and sidebands.
    Shaft,
    /// Amplitudes of both kinds.
    Spectral,
    /// Measures of several kinds.
    Any,
}
