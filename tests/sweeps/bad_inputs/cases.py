"""The bad-input corpus: one case per line of CASES, run by run_corpus.py.

case(name, command, exit code, expected message substrings, setup=..., may_change=..., post=...)

- command: the gdsweep arguments (shell syntax), run in the case's own empty folder {W};
  {C} is this folder (tests/sweeps/bad_inputs); {CKPT} is the id of the checkpointed run below,
  {RUN0} the first run id of the good sweep. An argument with `*` is a glob in {W}.
- exit code: exactly this (engine/common/input_error.hpp, sweeps/README.md): 2 bad input or refused
  output, 4 I/O error, 5 stopped early; 0 only for a "recovered" case (a damaged file gdsweep is
  documented to get past).
- expected substrings: all must appear in stderr + stdout: the key, the value, the rule, the
  file - what the user needs to find the problem.
- setup, in order, each `op:arg` with paths relative to {W}:
    good_run:P            a good run file (good/tiny.toml, 10 grains) at P
    good_sweep:D          a good, complete sweep folder (good/tiny_plan.toml, 2 runs) at D
    checkpointed_sweep:D  a sweep folder stopped by --max-walltime (good/long_plan.toml): one run
                          with a real checkpoint D/checkpoints/<id>.a, no run file yet
    copy:SRC:DST          a corpus file (relative to {C}) copied to DST
    file:P                a user's text file at P;   dir:P  an empty folder
    foreign_h5:P          an HDF5 file that is not gdsweep's (format = "someone-elses-data")
    garbage:P             8 KiB of random bytes written to P (P may be a glob: the first match)
    truncate:GLOB         the first match cut to half its size
    chmod:MODE:P          (cases marked nonroot: root ignores file modes)
  Everything set up is checksummed before the command and must be unchanged after it; nothing
  new may be left, except paths matching may_change (recovered cases) and a sweep folder's lock
  file.
- post (recovered cases): h5status:GLOB=STATUS / h5format:GLOB=FORMAT on the files it left.
- nonroot: the reason the case needs a non-root user (skipped, and not counted, as root).
"""
from collections import namedtuple

Case = namedtuple("Case", "name cmd code expect setup may_change post nonroot")


def case(name, cmd, code, expect, setup=(), may_change=(), post=(), nonroot=""):
    return Case(name, cmd, code, list(expect), list(setup), list(may_change), list(post), nonroot)


S = "{C}/scenes/"       # scene files, named by what is wrong
P = "{C}/plans/"        # plan files, named by what is wrong
TINY = "{C}/good/tiny.toml"
TINY_PLAN = "{C}/good/tiny_plan.toml"
OUT = "-o out.h5 -q"    # a run's output: must not appear

CASES = [
    # ---- malformed TOML -----------------------------------------------------------------------------
    case("scene_malformed_unclosed_table", f"run {S}malformed_unclosed_table.toml {OUT}", 2,
         ["malformed_unclosed_table.toml:3:", "malformed TOML", "expected ']'"]),
    case("scene_malformed_duplicate_key", f"run {S}malformed_duplicate_key.toml {OUT}", 2,
         ["malformed_duplicate_key.toml:4:", "malformed TOML", "redefine", "count"]),
    case("scene_malformed_missing_value", f"scene {S}malformed_missing_value.toml", 2,
         ["malformed_missing_value.toml:3:", "malformed TOML", "expected value"]),
    case("scene_random_bytes", f"run scene.toml {OUT}", 2, ["scene.toml:", "malformed TOML"], setup=["garbage:scene.toml"]),
    case("plan_malformed_toml", f"sweep {P}malformed_toml.toml -o sw", 2,
         ["malformed_toml.toml:4:", "malformed TOML", "end-of-file"], setup=["good_sweep:sw"]),

    # ---- wrong types ------------------------------------------------------------------------------
    case("scene_count_is_string", f"run {S}wrong_type_count_is_string.toml {OUT}", 2,
         ['particles.count = "ten"', "must be an integer"]),
    case("scene_count_is_float", f"scene {S}wrong_type_count_is_float.toml", 2, ["particles.count = 10.5", "must be an integer"]),
    case("scene_frequency_is_bool", f"scene {S}wrong_type_frequency_is_bool.toml", 2, ["drive.frequency = true", "must be a number"]),
    case("scene_section_is_number", f"scene {S}wrong_type_section_is_number.toml", 2,
         ["particles = 5", "is a section", "[particles]"]),
    case("scene_obstacle_position_not_xyz", f"scene {S}obstacle_position_not_xyz.toml", 2,
         ["obstacles.positions[0]", "must be [x, y, z]"]),

    # ---- NaN, inf, negative, zero ----------------------------------------------------------------------
    case("scene_nan_amplitude", f"run {S}nan_amplitude.toml {OUT}", 2, ["drive.amplitude_r = nan", "must be finite"]),
    case("scene_inf_frequency", f"scene {S}inf_frequency.toml", 2, ["drive.frequency = inf", "must be finite"]),
    case("scene_negative_primary_mass", f"run {S}negative_primary_mass.toml {OUT}", 2, ["primary.mass = -2.37", "must be > 0"]),
    case("scene_zero_grain_radius", f"scene {S}zero_grain_radius.toml", 2, ["particles.radius = 0", "must be > 0"]),
    case("scene_negative_grain_count", f"scene {S}negative_grain_count.toml", 2, ["particles.count = -5", "must be >= 0"]),
    case("scene_negative_dt", f"scene {S}negative_dt.toml", 2, ["time.dt = -1e-06", "must be > 0"]),
    case("scene_softening_below_one", f"scene {S}softening_below_one.toml", 2, ["contact.softening = 0.5", "must be >= 1"]),
    case("scene_zero_frequency", f"scene {S}zero_frequency.toml", 2, ["drive.frequency = 0", "must be > 0"]),
    case("scene_poisson_ratio_above_half", f"scene {S}poisson_ratio_above_half.toml", 2,
         ["particles.poisson_ratio = 0.7", "(-1, 0.5)"]),

    # ---- impossible geometry and time ---------------------------------------------------------------
    case("scene_grains_do_not_fit", f"run {S}grains_do_not_fit.toml {OUT}", 2,
         ["particles.count = 1000", "% of the free volume; at most 50 % fit"]),
    case("scene_box_narrower_than_a_grain", f"scene {S}box_narrower_than_a_grain.toml", 2,
         ["box.side = 0.0045", "at least one grain diameter"]),
    case("scene_obstacle_outside_cavity", f"run {S}obstacle_outside_cavity.toml {OUT}", 2,
         ["obstacles.positions[1] = [0, 0, 0.2]", "must lie inside the cavity"]),
    case("scene_obstacle_overlapping_wall", f"scene {S}obstacle_overlapping_wall.toml", 2,
         ["obstacles.positions[0] = [0.018, 0, 0.05]", "without touching its walls"]),
    case("scene_obstacles_overlapping_each_other", f"scene {S}obstacles_overlapping_each_other.toml", 2,
         ["obstacles.positions[1] = [0.001, 0, 0.05]", "overlaps obstacle 0"]),
    case("scene_obstacle_inside_cone", f"scene {S}obstacle_inside_cone.toml", 2, ["obstacles.positions[0]", "overlaps the cone"]),
    case("scene_cone_taller_than_cavity", f"run {S}cone_taller_than_cavity.toml {OUT}", 2,
         ["cone.height = 0.2", "below the ceiling at 0.1095 m"]),
    case("scene_cone_wider_than_box", f"scene {S}cone_wider_than_box.toml", 2, ["cone.diameter = 0.05", "must not exceed the box side"]),
    case("scene_transient_longer_than_duration", f"scene {S}transient_longer_than_duration.toml", 2,
         ["time.transient = 0.5", "must be shorter than", "time.duration = 0.2"]),
    case("scene_dt_above_stability_bound", f"run {S}dt_above_stability_bound.toml {OUT}", 2,
         ["time.dt = 5e-05", "exceeds the stability bound"]),
    case("scene_stretched_dt_above_stability_bound", f"run {S}stretched_dt_above_stability_bound.toml {OUT}", 2,
         ["time.dt = 5e-06 (stretched to 1e-05 s by time.step_rule = \"impact\")", "exceeds the stability bound"]),
    case("scene_sample_rate_above_step_rate", f"scene {S}sample_rate_above_step_rate.toml", 2,
         ["record.sample_rate = 2e+06", "must not exceed 1/dt"]),

    # ---- unknown keys and values (the nearest valid one suggested) ------------------------------------
    case("scene_unknown_key_typo", f"run {S}unknown_key_typo.toml {OUT}", 2, ["contact.muu = 0.3", "unknown key; did you mean contact.mu?"]),
    case("scene_unknown_section_typo", f"scene {S}unknown_section_typo.toml", 2, ["partcles", "unknown key; did you mean particles?"]),
    case("scene_unknown_preset", f"scene {S}unknown_preset.toml", 2, ['preset = "flatt"', "valid presets: flat, cone, obstacles"]),
    case("scene_unknown_preset_on_command_line", f"run flatt {OUT}", 2,
         ['scene = "flatt"', "neither a preset", "did you mean flat?"]),
    case("scene_enum_value_unknown", f"scene {S}enum_value_unknown.toml", 2, ['cone.orientation = "sideways"', "apex_up, funnel"]),
    case("scene_step_rule_unknown", f"scene {S}step_rule_unknown.toml", 2, ['time.step_rule = "auto"', "fixed, impact"]),
    case("scene_particles_mode_unknown", f"run {S}particles_mode_unknown.toml {OUT}", 2, ['record.particles = "sometimes"', "off, steps, phase"]),
    case("scene_particles_phase_in_degrees", f"scene {S}particles_phase_in_degrees.toml", 2, ["record.particles_phase = 360", "[0, 2 pi) rad"]),
    case("scene_unknown_signal", f"scene {S}unknown_signal.toml", 2, ['record.signals = "zz"', "unknown signal"]),

    # ---- --set -------------------------------------------------------------------------------------------
    case("set_value_not_a_number", "scene flat --set contact.mu=abc", 2, ['contact.mu = "abc"', "must be a number"]),
    case("set_without_equals", "scene flat --set contact.mu", 2, ['--set = "contact.mu"', "KEY=VALUE"]),
    case("set_unknown_key", f"run flat {OUT} --set drive.amplitud_r=1.0", 2,
         ["drive.amplitud_r = 1", "did you mean drive.amplitude_r?"]),
    case("set_nan", "scene flat --set drive.frequency=nan", 2, ["drive.frequency = nan", "must be finite"]),
    case("set_negative_density", f"run {TINY} {OUT} --set particles.density=-7800", 2, ["particles.density = -7800", "must be > 0"]),

    # ---- missing or unreadable input files -----------------------------------------------------------
    case("scene_file_missing", f"run no_such_scene.toml {OUT}", 2, ['scene file = "no_such_scene.toml"', "cannot be opened"]),
    case("scene_file_is_a_folder", f"run adir.toml {OUT}", 2, ['scene file = "adir.toml"', "cannot be read", "Is a directory"],
         setup=["dir:adir.toml"]),
    case("scene_file_unreadable_proc", "scene /proc/self/mem", 2, ['"/proc/self/mem"', "cannot be read"]),
    case("scene_file_unreadable_mode", "scene locked.toml", 2, ['scene file = "locked.toml"', "cannot be opened"],
         setup=["copy:good/tiny.toml:locked.toml", "chmod:000:locked.toml"], nonroot="chmod 000 on the scene file"),
    case("plan_missing", "sweep no_such_plan.toml -o sw", 2, ['plan = "no_such_plan.toml"', "cannot be opened"]),
    case("plan_is_a_folder", "sweep aplan -o sw", 2, ['plan = "aplan"', "cannot be read", "Is a directory"], setup=["dir:aplan"]),
    case("settled_file_missing", f"run {TINY} {OUT} --settled no_such.h5", 2, ['settled state = "no_such.h5"', "cannot be read"]),
    case("settled_file_random_bytes", f"run {TINY} {OUT} --settled settled.h5", 2, ['settled state = "settled.h5"', "cannot open HDF5"],
         setup=["garbage:settled.h5"]),
    case("settled_file_foreign_hdf5", f"run {TINY} {OUT} --settled foreign.h5", 2, ['settled state = "foreign.h5"', "settled"],
         setup=["foreign_h5:foreign.h5"]),
    case("settled_file_of_another_scene", f"run flat {OUT} --settled good.h5", 2, ['--settled = "good.h5"', "was made for another scene"],
         setup=["good_run:good.h5"]),

    # ---- checkpoints -----------------------------------------------------------------------------------
    case("checkpoint_truncated_as_settled", f"run {TINY} {OUT} --settled swc/checkpoints/*.a", 2,
         ["settled state", "swc/checkpoints/", "cannot open HDF5"],
         setup=["checkpointed_sweep:swc", "truncate:swc/checkpoints/*.a"]),
    case("checkpoint_truncated_and_garbage_resume", "sweep {C}/good/long_plan.toml -o swc --threads 1 --progress none", 0,
         ["note: ignoring checkpoint", "swc/checkpoints/", ".a:", ".b:"],
         setup=["checkpointed_sweep:swc", "truncate:swc/checkpoints/*.a", "garbage:swc/checkpoints/{CKPT}.b"],
         may_change=["swc/*"], post=["h5status:swc/runs/*.h5=completed", "h5format:swc/store.h5=gdsweep-sweep"]),

    # ---- outputs: existing, unwritable, impossible -------------------------------------------------
    case("run_output_exists", f"run {TINY} -o good.h5 -q", 2, ['-o = "good.h5"', "exists; pass --force"], setup=["good_run:good.h5"]),
    case("run_particles_folder_exists", f"run {TINY} -o out.h5 -q --set record.particles=steps", 2,
         ['record.particles = "out.vtk"', "the frames' folder exists", "--force"], setup=["dir:out.vtk", "file:out.vtk/notes.txt"]),
    case("run_force_with_bad_scene_keeps_output", f"run {S}negative_primary_mass.toml -o good.h5 -q --force", 2,
         ["primary.mass = -2.37"], setup=["good_run:good.h5"]),
    case("run_output_is_the_scene_file", "run tiny.toml -o tiny.toml -q", 2, ['-o = "tiny.toml"', "exists"],
         setup=["copy:good/tiny.toml:tiny.toml"]),
    case("run_output_is_a_folder", f"run {TINY} -o adir -q --force", 2, ['-o = "adir"', "is a folder"], setup=["dir:adir"]),
    case("run_output_folder_missing", f"run {TINY} -o no_such_dir/out.h5 -q", 2, ['"no_such_dir/out.h5"', "does not exist"]),
    case("run_output_under_a_file", f"run {TINY} -o afile/out.h5 -q", 2, ['"afile/out.h5"', "afile is not a folder"], setup=["file:afile"]),
    case("run_output_unwritable_proc", f"run {TINY} -o /proc/gdsweep_corpus.h5 -q", 2,
         ['"/proc/gdsweep_corpus.h5"', "the folder /proc is not writable"]),
    case("run_output_readonly_folder", f"run {TINY} -o ro/out.h5 -q", 2, ['"ro/out.h5"', "the folder ro is not writable"],
         setup=["dir:ro", "chmod:555:ro"], nonroot="chmod 555 on the output folder"),
    case("run_save_settled_unwritable", f"run {TINY} {OUT} --save-settled /proc/gdsweep_settled.h5", 2,
         ['--save-settled = "/proc/gdsweep_settled.h5"', "not writable"]),
    case("sweep_output_is_a_file", f"sweep {TINY_PLAN} -o afile", 2, ['-o = "afile"', "exists and is not a folder"], setup=["file:afile"]),
    case("sweep_output_foreign_folder", f"sweep {TINY_PLAN} -o mine", 2, ['-o = "mine"', "not a gdsweep sweep folder"],
         setup=["dir:mine", "file:mine/thesis.tex"]),
    case("sweep_output_other_base_without_force", "sweep {C}/good/other_base_plan.toml -o sw", 2,
         ['-o = "sw"', "holds a sweep of another base scene", "time.duration", "--force"], setup=["good_sweep:sw"]),
    case("sweep_output_under_a_file", f"sweep {TINY_PLAN} -o afile/sw", 2, ['"afile/sw"', "cannot be created"], setup=["file:afile"]),
    case("sweep_output_unwritable_proc", f"sweep {TINY_PLAN} -o /proc/gdsweep_corpus_sweep", 2,
         ['"/proc/gdsweep_corpus_sweep"', "cannot be created"]),
    case("sweep_corrupt_manifest", f"sweep {TINY_PLAN} -o sw", 2, ["sw/sweep.toml", "not a readable sweep manifest"],
         setup=["good_sweep:sw", "garbage:sw/sweep.toml"]),

    # ---- plans -------------------------------------------------------------------------------------
    case("plan_unknown_top_level_key", f"sweep {P}unknown_top_level_key.toml -o sw", 2,
         ["axis = {...}", "unknown plan key (did you mean axes?)"], setup=["good_sweep:sw"]),
    case("plan_axis_empty_list", f"sweep {P}axis_empty_list.toml -o sw", 2, ["axes.U_r = []", "an axis needs at least one value"],
         setup=["good_sweep:sw"]),
    case("plan_axis_empty_values", f"sweep {P}axis_empty_values.toml -o new", 2, ["axes.f = []", "at least one value"]),
    case("plan_axis_range_zero_points", f"sweep {P}axis_range_zero_points.toml -o new", 2, ["axes.U_r.n = 0", "must be >= 1"]),
    case("plan_axis_log_range_from_zero", f"sweep {P}axis_log_range_from_zero.toml -o new", 2,
         ["axes.U_r.log", "a log range needs positive ends"]),
    case("plan_axis_unknown_key", f"sweep {P}axis_unknown_key.toml -o sw", 2,
         ["axes.contact.muu", "unknown key; did you mean contact.mu?"], setup=["good_sweep:sw"]),
    case("plan_refine_axis_not_in_axes", f"sweep {P}refine_axis_not_in_axes.toml -o sw", 2,
         ['refine.axes = "mu"', "is not an axis of [axes] (axes: U_r, f)"], setup=["good_sweep:sw"]),
    case("plan_refine_levels_zero", f"sweep {P}refine_levels_zero.toml -o new", 2, ["refine.levels = 0", "must be an integer from 1 to 12"]),
    case("plan_refine_axis_integer_ends", f"sweep {P}refine_axis_integer_ends.toml -o new", 2,
         ["axes.f.lin = [10, 20]", "a refined axis needs real ends"]),
    case("plan_refine_axis_not_a_range", f"sweep {P}refine_axis_not_a_range.toml -o new", 2,
         ["axes.U_r", "a refined axis must be a range { lin = [a, b], n = N }"]),
    case("plan_refine_no_criterion", f"sweep {P}refine_no_criterion.toml -o new", 2, ["refine.verdict = false", "a refinement needs a criterion"]),
    case("plan_refine_negative_tolerance", f"sweep {P}refine_negative_tolerance.toml -o sw", 2,
         ["refine.eta = -0.05", "must be a tolerance > 0"], setup=["good_sweep:sw"]),
    case("plan_axis_value_wrong_type", f"sweep {P}axis_value_wrong_type.toml -o new", 2, ['axes.f = "low"', "must be a number"]),
    case("plan_axis_value_negative", f"sweep {P}axis_value_negative.toml -o new", 2, ["axes.particles.density = -7800", "must be > 0"]),
    case("plan_axis_replicates_zero", f"sweep {P}axis_replicates_zero.toml -o new", 2, ["axes.seed.replicates = 0", "must be an integer >= 1"]),
    case("plan_geometry_not_a_string", f"sweep {P}geometry_not_a_string.toml -o new", 2, ["axes.geometry = 1", "preset names or scene files"]),
    case("plan_geometry_missing_file", f"sweep {P}geometry_missing_file.toml -o new", 2,
         ['axes.geometry = "no_such_design.toml"', "no_such_design.toml", "cannot be opened"]),
    case("plan_base_missing_file", f"sweep {P}base_missing_file.toml -o new", 2, ['base = "no_such_base.toml"', "cannot be opened"]),
    case("plan_base_unknown_preset", f"sweep {P}base_unknown_preset.toml -o new", 2, ['base = "flatt"', "neither a preset", "did you mean flat?"]),
    case("plan_set_value_wrong_type", f"sweep {P}set_value_wrong_type.toml -o sw", 2, ['set.time.dt = "small"', "must be a number"],
         setup=["good_sweep:sw"]),
    case("plan_set_unknown_key", f"sweep {P}set_unknown_key.toml -o new", 2, ["set.time.duraton", "did you mean time.duration?"]),
    case("plan_set_breaks_base_scene", f"sweep {P}set_breaks_base_scene.toml -o new", 2,
         ['base = "flat"', "with [set] applied", "time.transient = 0.3", "must be shorter"]),
    case("plan_checkpoint_negative", f"sweep {P}checkpoint_negative.toml -o new", 2, ["checkpoint.every_wall_s = -5", "must be a number >= 0"]),
    case("plan_point_value_wrong_type", f"sweep {P}points_value_wrong_type.toml -o new", 2, ['points[0].U_r = "large"', "must be a number"]),

    # ---- command-line flags -------------------------------------------------------------------------
    case("flag_threads_zero", f"sweep {TINY_PLAN} -o sw --threads 0", 2, ["--threads: 0", "must be a whole number >= 1"],
         setup=["good_sweep:sw"]),
    case("flag_threads_negative", f"sweep {TINY_PLAN} -o new --threads -2", 2, ["--threads: -2", "must be a whole number >= 1"]),
    case("flag_threads_not_a_number", f"sweep {TINY_PLAN} -o new --threads two", 2, ["--threads: two", "must be a whole number"]),
    case("flag_max_walltime_negative", f"sweep {TINY_PLAN} -o new --max-walltime -1", 2, ["--max-walltime: -1", "must be a number of seconds >= 0"]),
    case("flag_progress_unknown", f"sweep {TINY_PLAN} -o new --progress fancy", 2, ["--progress", "fancy"]),
    case("flag_misspelt", f"sweep {TINY_PLAN} -o new --thread 2", 2, ["--thread"]),
    case("flag_output_missing", f"run {TINY}", 2, ["--output is required"]),
    case("flag_unknown_subcommand", f"swep {TINY_PLAN}", 2, ["swep"]),
    case("flag_analyse_min_periods_negative", "analyse good.h5 --min-periods -3", 2, ["--min-periods: -3", "must be a whole number >= 1"],
         setup=["good_run:good.h5"]),

    # ---- status, maps on missing, foreign or damaged folders ---------------------------------------
    case("status_missing_folder", "status no_such_sweep", 2, ['DIR = "no_such_sweep"', "not a gdsweep sweep folder"]),
    case("status_foreign_folder", "status mine", 2, ['DIR = "mine"', "not a gdsweep sweep folder (no sweep.toml)"],
         setup=["dir:mine", "file:mine/notes.txt"]),
    case("status_on_a_file", "status foreign.h5", 2, ['DIR = "foreign.h5"', "not a gdsweep sweep folder"], setup=["foreign_h5:foreign.h5"]),
    case("status_corrupt_manifest", "status sw", 2, ["sw/sweep.toml", "not a readable sweep manifest"],
         setup=["good_sweep:sw", "garbage:sw/sweep.toml"]),
    case("status_digest_store_truncated", "status sw --digest", 2, ['store = "sw/store.h5"', "cannot be opened as HDF5", "gdsweep maps"],
         setup=["good_sweep:sw", "truncate:sw/store.h5"]),
    case("status_digest_store_random_bytes", "status sw --digest", 2, ['store = "sw/store.h5"', "cannot be opened as HDF5"],
         setup=["good_sweep:sw", "garbage:sw/store.h5"]),
    case("status_digest_store_foreign_hdf5", "status sw --digest", 2, ['store = "sw/store.h5"', "not a gdsweep store"],
         setup=["good_sweep:sw", "foreign_h5:sw/store.h5"]),
    case("maps_missing_folder", "maps no_such_sweep --no-plot", 2, ['DIR = "no_such_sweep"', "not a gdsweep sweep folder"]),
    case("maps_foreign_folder", "maps mine --no-plot", 2, ['DIR = "mine"', "not a gdsweep sweep folder"], setup=["dir:mine", "file:mine/notes.txt"]),
    case("maps_corrupt_manifest", "maps sw --no-plot", 2, ["sw/sweep.toml", "not a readable sweep manifest"],
         setup=["good_sweep:sw", "garbage:sw/sweep.toml"]),
    case("maps_rebuilds_garbage_store", "maps sw --no-plot", 0, ["map(s) written to sw/store.h5"],
         setup=["good_sweep:sw", "garbage:sw/store.h5"], may_change=["sw/store.h5", "sw/maps", "sw/maps/*"],
         post=["h5format:sw/store.h5=gdsweep-sweep"]),
    case("sweep_reruns_garbage_run_file", f"sweep {TINY_PLAN} -o sw --threads 1 --progress none", 0, ["1 run now"],
         setup=["good_sweep:sw", "garbage:sw/runs/{RUN0}.h5"], may_change=["sw/runs/{RUN0}.h5", "sw/store.h5"],
         post=["h5status:sw/runs/*.h5=completed"]),

    # ---- analyse, plot on missing, foreign or damaged files ---------------------------------------
    case("analyse_missing_file", "analyse no_such_run.h5", 2, ["no_such_run.h5: no such file"]),
    case("analyse_folder", "analyse adir", 2, ["adir: cannot open HDF5 file"], setup=["dir:adir"]),
    case("analyse_garbage_run_file", "analyse sw/runs/*.h5", 2, ["sw/runs/", "cannot open HDF5 file"],
         setup=["good_sweep:sw", "garbage:sw/runs/*.h5"]),
    case("analyse_truncated_run_file", "analyse good.h5", 2, ["good.h5: cannot open HDF5 file"], setup=["good_run:good.h5", "truncate:good.h5"]),
    case("analyse_foreign_hdf5", "analyse foreign.h5", 2, ["foreign.h5: not a gdsweep run file"], setup=["foreign_h5:foreign.h5"]),
    case("analyse_sweep_store", "analyse sw/store.h5", 2, ["sw/store.h5: not a gdsweep run file", "runs/<id>.h5"], setup=["good_sweep:sw"]),
    case("plot_maps_missing_folder", "plot maps no_such_sweep -o m", 2, ["no_such_sweep: no such file or folder"]),
    case("plot_maps_truncated_store", "plot maps sw -o m", 2, ["sw/store.h5: not a readable HDF5 store"],
         setup=["good_sweep:sw", "truncate:sw/store.h5"]),
    case("plot_trajectory_foreign_hdf5", "plot trajectory foreign.h5 -o t", 2, ["foreign.h5", "missing dataset /signals/t"],
         setup=["foreign_h5:foreign.h5"]),
]
