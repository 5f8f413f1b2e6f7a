"""The canonical scenario (a run folder's scenario.toml, every key explicit) as plain SI values.

docs/scenario-format.md: every numeric key carries its unit in its name; `_deg`, `_degps` are
converted to rad, rad/s on load. The canonical file is read, not the scenario the user wrote, so
there are no defaults or `base =` files to resolve here: the file names every value.
"""
import math
import tomllib

# Keys in degrees (deg or deg/s) that the model needs in radians.
def _rad(value_deg):
    # from the C++ because the docs do not say how: the loader multiplies the file value by
    # pi/180 (scenario/src/scenario_reader.cpp, `value * scale`, scale = kPi / 180). math.radians is
    # the same product x * (pi / 180).
    return math.radians(value_deg)


class Scenario:
    """Plain attribute bag built from the canonical TOML (no validation beyond presence: hil-sim
    has already checked ranges when it wrote the file)."""

    def __init__(self, doc):
        self.doc = doc
        run = doc["run"]
        self.name = doc["name"]
        self.dt_s_file = float(run["dt_s"])
        self.duration_s = float(run["duration_s"])
        # Time base (docs/conventions.md): integer nanoseconds, t_k = double(k dt_ns) 1e-9.
        # from the C++ because the docs do not say: dt_ns = llround(dt_s 1e9), the number of steps
        # is llround(duration / dt_s), and the dt every core is stepped with is double(dt_ns) 1e-9
        # (sim/src/in_process_runner.cpp, scenario/src/scenario_factories.cpp Scenario::dt_ns, steps).
        # The dt sentence is now in docs/plant.md "Integration".
        self.dt_ns = int(round(self.dt_s_file * 1e9))
        self.steps = int(round(self.duration_s / self.dt_s_file))
        self.dt_s = float(self.dt_ns) * 1e-9
        self.rk4_substeps = int(run["rk4_substeps"])
        self.command_delay_steps = int(run["command_delay_steps"])
        self.output_delay_steps = int(run["output_delay_steps"])

        ac = doc["aircraft"]
        self.aircraft = {
            "mass_kg": float(ac["mass_kg"]),
            "pitch_inertia_kgm2": float(ac["pitch_inertia_kgm2"]),
            "wing_area_m2": float(ac["wing_area_m2"]),
            "mean_chord_m": float(ac["mean_chord_m"]),
            "airspeed_mps": float(ac["airspeed_mps"]),
            "air_density_kgpm3": float(ac["air_density_kgpm3"]),
            "thrust_n": float(ac["thrust_n"]),
            "gravity_mps2": float(ac["gravity_mps2"]),
            "cl0": float(ac["cl0"]),
            "cl_alpha_per_rad": float(ac["cl_alpha_per_rad"]),
            "cm0": float(ac["cm0"]),
            "cm_alpha_per_rad": float(ac["cm_alpha_per_rad"]),
            "cm_q_per_rad": float(ac["cm_q_per_rad"]),
            "cm_delta_per_rad": float(ac["cm_delta_per_rad"]),
            "elevator_sign": ac["elevator_sign"],
            "cm_ih_per_rad": float(ac.get("cm_ih_per_rad", 0.0)),
        }
        self.aero_scale = {k: float(v) for k, v in ac["scale"].items()}
        # docs/plant.md "Trimmable horizontal stabiliser": trim = true means the incidence that
        # trims at initial.gamma with the elevator at zero; the oracle computes it itself and uses
        # the file's incidence_deg only when trim is false.
        st = ac.get("stabiliser", {})
        self.stabiliser_trim = bool(st.get("trim", False))
        self.stabiliser_incidence_rad = _rad(float(st.get("incidence_deg", 0.0)))
        # The cargo extraction (docs/plant.md "Cargo extraction") is not modelled here: refuse
        # rather than compare against a plant the oracle does not know.
        if bool(doc.get("cargo", {}).get("enabled", False)):
            raise ValueError("cargo.enabled = true: the oracle does not model the cargo extraction")

        ini = doc["initial"]
        self.initial_trim = bool(ini["trim"])
        self.initial_gamma_rad = _rad(float(ini["gamma_deg"]))
        self.initial_theta_rad = _rad(float(ini["theta_deg"]))
        self.initial_q_radps = _rad(float(ini["q_degps"]))

        ref = doc["reference"]
        self.reference = {
            "amplitude_rad": _rad(float(ref["amplitude_deg"])),
            "frequency_radps": float(ref["frequency_radps"]),
            "bias_rad": _rad(float(ref["bias_deg"])),
        }

        dist = doc.get("disturbance", {})
        self.d_w = [dict(c) for c in dist.get("d_w", [])]
        self.d_n = [dict(c) for c in dist.get("d_n", [])]

        act = doc["actuator"]
        self.actuator_chain = list(act["chain"])
        gf = act["general_form"]
        self.general_form = {k: float(v) for k, v in gf.items()}
        dz = act["dead_zone"]
        self.dead_zone = {k: float(v) for k, v in dz.items()}
        bl = act["backlash"]
        self.backlash = {k: float(v) for k, v in bl.items()}
        sat = act["saturation"]
        self.saturation = {"min_rad": _rad(float(sat["min_deg"])),
                           "max_rad": _rad(float(sat["max_deg"]))}
        rl = act["rate_limit"]
        self.rate_limit = {"max_rate_radps": _rad(float(rl["max_rate_degps"])),
                           "initial_output_rad": _rad(float(rl["initial_output_deg"]))}
        lag = act["lag"]
        self.lag = {"time_constant_s": float(lag["time_constant_s"]),
                    "initial_output_rad": _rad(float(lag["initial_output_deg"]))}

        ctl = doc["controller"]
        self.law = ctl["law"]
        dsc = dict(ctl["dsc"])
        self.dsc = {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
                    for k, v in dsc.items()}
        self.dsc["rbf_points_per_axis"] = int(dsc["rbf_points_per_axis"])
        self.dsc["freeze_zeta_while_limited"] = bool(dsc["freeze_zeta_while_limited"])
        self.dsc["command_limit_rad"] = _rad(float(dsc["command_limit_deg"]))
        pid = ctl["pid"]
        self.pid = {
            "f5_nominal_per_s": float(pid["f5_nominal_per_s"]),
            "elevator_trim_rad": _rad(float(pid["elevator_trim_deg"])),
            "kp_gamma": float(pid["kp_gamma"]),
            "ki_gamma_per_s": float(pid["ki_gamma_per_s"]),
            "kp_theta_per_s": float(pid["kp_theta_per_s"]),
            "ki_theta_per_s2": float(pid["ki_theta_per_s2"]),
            "kq_s": float(pid["kq_s"]),
            "alpha_command_limit_rad": _rad(float(pid["alpha_command_limit_deg"])),
            "command_limit_rad": _rad(float(pid["command_limit_deg"])),
        }

    def step_time_s(self, k):
        # docs/conventions.md: t_k = double(k dt_ns) 1e-9 (integer product, then one rounding).
        return float(k * self.dt_ns) * 1e-9


def load(path):
    with open(path, "rb") as f:
        return Scenario(tomllib.load(f))


def loads(text):
    return Scenario(tomllib.loads(text))
