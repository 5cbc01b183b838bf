// Malformed scenario configs: each must give a clear Error naming the file, the line and the
// key, never a crash or a silent default. Also checked through the CLI (exit status 2).
#include "soydem/config.hpp"

#include <gtest/gtest.h>
#include <fmt/core.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

using namespace soydem;

namespace {

// A valid base scenario; each case replaces or adds lines.
const char* kBase = R"(simulation:
  duration: 0.001
  gravity: [0, 0, -9.81]
materials:
  glass: {density: 2800, youngs_modulus: 4.8e10, poisson_ratio: 0.2}
interactions:
  - {materials: [glass, glass], restitution: 0.5, friction: 0.3}
templates:
  ball: {material: glass, sphere: {radius: 0.01}}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: glass}
particles:
  - {template: ball, position: [0, 0, 0.02]}
)";

struct BrokenCase {
  const char* name;
  std::string text;     // full config text
  std::string expect;   // substring of the message
  int line;             // expected line in the message (0: not checked)
};
// GoogleTest names a case by this (its fallback prints the struct's bytes, padding included,
// which valgrind reports as a read of uninitialised memory).
void PrintTo(const BrokenCase& c, std::ostream* os) { *os << c.name; }

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << "test setup: '" << from << "' not in base";
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

std::vector<BrokenCase> cases() {
  const std::string b = kBase;
  return {
      {"yaml_syntax_error", replace(b, "duration: 0.001", "duration: [0.001"), "YAML syntax error", 0},
      {"tab_indentation", replace(b, "  gravity:", "\tgravity:"), "YAML syntax error", 0},
      {"not_a_map", "- just\n- a list\n", "must be a YAML map", 0},
      {"empty_file", "", "must be a YAML map", 0},
      {"unknown_top_key", b + "colour: red\n", "unknown key 'colour'", 14},
      {"unknown_simulation_key", replace(b, "  duration: 0.001", "  duration: 0.001\n  duratoin: 2"),
       "unknown key 'duratoin'", 3},
      {"missing_simulation", replace(b, "simulation:\n  duration: 0.001\n  gravity: [0, 0, -9.81]\n", ""),
       "missing required key 'simulation'", 0},
      {"missing_duration", replace(b, "  duration: 0.001\n", ""), "missing required key 'duration'", 0},
      {"duration_not_number", replace(b, "duration: 0.001", "duration: soon"), "expected a number, got 'soon'", 2},
      {"duration_negative", replace(b, "duration: 0.001", "duration: -1"), "must be greater than zero", 2},
      {"duration_huge", replace(b, "duration: 0.001", "duration: 1e12"), "million seconds", 2},
      {"duration_nan", replace(b, "duration: 0.001", "duration: .nan"), "expected a", 2},
      {"gravity_two_numbers", replace(b, "gravity: [0, 0, -9.81]", "gravity: [0, -9.81]"),
       "three numbers", 3},
      {"gravity_text", replace(b, "gravity: [0, 0, -9.81]", "gravity: down"), "three numbers", 3},
      // Named at the time step (it was "broken.yaml: time step ...", no key and no line).
      {"time_step_too_large", replace(b, "  duration: 0.001", "  duration: 0.001\n  time_step: 1.0e-3"),
       "'simulation.time_step': time step 0.001 s is too large", 3},
      {"linear_time_step_too_large",
       replace(replace(b, "  duration: 0.001", "  duration: 0.001\n  time_step: 1.0e-2"), "friction: 0.3}",
               "friction: 0.3, normal_stiffness: 1000}") +
           "contact: {law: linear}\n",
       "'simulation.time_step': time step 0.01 s is too large", 3},
      {"threads_fraction", replace(b, "  duration: 0.001", "  duration: 0.001\n  threads: 1.5"),
       "whole number", 3},
      // A key with no value took its default silently (`friction:` is a YAML null).
      {"optional_key_without_value", replace(b, "  duration: 0.001", "  duration: 0.001\n  threads:"),
       "'simulation.threads': no value given", 3},
      {"optional_key_null", replace(b, "friction: 0.3}", "friction: ~}"),
       "'interactions.0.friction': no value given", 7},
      {"required_key_without_value", replace(b, "duration: 0.001", "duration:"),
       "'simulation.duration': no value given for this required key", 2},
      {"template_without_value", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}", "ball:"),
       "'templates.ball': no value given: expected a map", 0},
      {"material_without_value", replace(b, "glass: {density: 2800, youngs_modulus: 4.8e10, poisson_ratio: 0.2}",
                                         "glass:"),
       "'materials.glass': no value given: expected a map", 0},
      {"threads_huge", replace(b, "  duration: 0.001", "  duration: 0.001\n  threads: 100000"),
       "between 0 and 1024", 3},
      {"negative_density", replace(b, "density: 2800", "density: -2800"), "must be greater than zero", 5},
      {"zero_modulus", replace(b, "youngs_modulus: 4.8e10", "youngs_modulus: 0"), "must be greater than zero", 5},
      {"poisson_half", replace(b, "poisson_ratio: 0.2", "poisson_ratio: 0.5"), "Poisson's ratio must lie in", 5},
      {"poisson_text", replace(b, "poisson_ratio: 0.2", "poisson_ratio: rubber"), "expected a number", 5},
      {"material_unknown_key", replace(b, "poisson_ratio: 0.2}", "poisson_ratio: 0.2, colour: 1}"),
       "unknown key 'colour'", 5},
      {"restitution_zero", replace(b, "restitution: 0.5", "restitution: 0"), "restitution must lie in (0, 1]", 7},
      {"restitution_above_one", replace(b, "restitution: 0.5", "restitution: 1.2"), "restitution must lie in", 7},
      {"negative_friction", replace(b, "friction: 0.3", "friction: -0.3"), "must not be negative", 7},
      {"pair_unknown_material", replace(b, "materials: [glass, glass]", "materials: [glass, steel]"),
       "steel", 7},
      {"pair_three_materials", replace(b, "materials: [glass, glass]", "materials: [glass, glass, glass]"),
       "two material names", 7},
      {"missing_pair", replace(b, "interactions:\n  - {materials: [glass, glass], restitution: 0.5, friction: 0.3}\n", ""),
       "glass", 0},
      {"unknown_law", b + "contact: {law: hooke}\n", "unknown contact law 'hooke'", 14},
      // A 100 000-character name was quoted whole; it is cut to its start and its length.
      {"unknown_law_very_long", b + "contact: {law: " + std::string(100000, 'h') + "}\n",
       "unknown contact law '" + std::string(60, 'h') + "... (100000 characters)'", 14},
      {"unknown_material_very_long", replace(b, "ball: {material: glass", "ball: {material: " + std::string(5000, 'w')),
       "unknown material '" + std::string(60, 'w') + "... (5000 characters)'", 0},
      {"unknown_rolling", b + "contact: {rolling: sticky}\n", "unknown rolling friction law 'sticky'", 14},
      {"linear_without_stiffness", b + "contact: {law: linear}\n", "needs normal_stiffness", 7},
      {"template_no_shape", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}", "ball: {material: glass}"),
       "a template needs one of", 9},
      {"template_unknown_material", replace(b, "ball: {material: glass,", "ball: {material: wood,"), "wood", 9},
      {"radius_negative", replace(b, "radius: 0.01", "radius: -0.01"), "must be greater than zero", 9},
      {"radius_bad_unit", replace(b, "radius: 0.01", "radius: 10 inch"), "unknown length unit 'inch'", 9},
      {"unknown_model", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                "ball: {material: glass, model: yan-7, variety: J-17}"),
       "yan-7", 0},
      {"unknown_variety", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                  "ball: {material: glass, model: yan-13, variety: Q-99}"),
       "Q-99", 0},
      {"disconnected_spheres", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                       "ball: {material: glass, spheres: [[0,0,0,0.01], [0.1,0,0,0.01]]}"),
       "does not overlap", 9},
      {"sphere_row_short", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                   "ball: {material: glass, spheres: [[0,0,0]]}"),
       "each sphere is [x, y, z, r]", 9},
      {"missing_csv", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                              "ball: {material: glass, spheres_csv: no_such_file.csv, unit: mm}"),
       "no_such_file.csv': cannot open it: No such file or directory", 9},
      {"unknown_wall_type", replace(b, "type: plane", "type: sphere"), "unknown wall type 'sphere'", 11},
      {"plane_zero_normal", replace(b, "normal: [0, 0, 1]", "normal: [0, 0, 0]"), "must not be zero", 11},
      {"box_inverted", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                               "type: box, lo: [1, 1, 1], hi: [0, 0, 0]"),
       "hi > lo", 11},
      {"box_unknown_face", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                                   "type: box, lo: [0, 0, 0], hi: [1, 1, 1], faces: [top]"),
       "unknown box face 'top'", 11},
      {"missing_stl", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]", "type: stl, file: nope.stl"),
       "nope.stl': cannot open it: No such file or directory", 11},
      // Not a file: a directory gave a stream-library error (exit 3), /dev/zero std::bad_alloc.
      {"stl_is_a_directory", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]", "type: stl, file: /tmp"),
       "'walls.0.file': STL file '/tmp': is a directory", 11},
      {"stl_is_a_device", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]", "type: stl, file: /dev/zero"),
       "'walls.0.file': STL file '/dev/zero': is a device, not a regular file", 11},
      // A model's size of 1e-200 m or 1e300 m said "mass must be > 0 (got inf)", naming no size.
      {"model_size_tiny", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                  "ball: {material: glass, model: yan-13, size: {L: 1e-200, W: 1e-200, T: 1e-200}}"),
       "'templates.ball.size': L, W and T must lie within 0.01 mm .. 1000 mm", 9},
      {"model_size_huge", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                  "ball: {material: glass, model: yan-13, size: {L: 1e300, W: 1e300, T: 1e300}}"),
       "'templates.ball.size': L, W and T must lie within 0.01 mm .. 1000 mm", 9},
      {"csv_is_a_directory", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                     "ball: {material: glass, spheres_csv: /tmp, unit: mm}"),
       "'templates.ball.spheres_csv': sphere table '/tmp': is a directory", 9},
      {"csv_is_a_device", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                  "ball: {material: glass, spheres_csv: /dev/zero, unit: mm}"),
       "'templates.ball.spheres_csv': sphere table '/dev/zero': is a device, not a regular file", 9},
      {"plate_pitch_small", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                                    "type: perforated_plate, length: 0.5, width: 0.1, hole_diameter: 8 mm, pitch: 7 mm"),
       "pitch must be larger", 11},
      {"motion_bad", replace(b, "material: glass}\nparticles", "material: glass, motion: wobble}\nparticles"),
       "expected 'stationary'", 11},
      {"motion_zero_velocity_distance",
       replace(b, "material: glass}\nparticles", "material: glass, motion: {velocity: [0,0,0], distance: 0.04}}\nparticles"),
       "non-zero velocity", 11},
      {"particle_unknown_template", replace(b, "template: ball, position", "template: bean, position"),
       "no template named 'bean'", 13},
      {"particle_missing_position", replace(b, "{template: ball, position: [0, 0, 0.02]}", "{template: ball}"),
       "missing required key 'position'", 13},
      {"particle_zero_quaternion",
       replace(b, "position: [0, 0, 0.02]}", "position: [0, 0, 0.02], orientation: [0, 0, 0, 0]}"),
       "must not be zero", 13},
      {"particles_not_list", replace(b, "particles:\n  - {template: ball, position: [0, 0, 0.02]}", "particles: ball"),
       "expected a list", 12},
      {"outputs_negative_interval", b + "outputs: {vtk: -1}\n", "must not be negative", 14},
      {"outputs_unknown", b + "outputs: {pictures: 3}\n", "unknown key 'pictures'", 14},
      {"outputs_bad_view", b + "outputs: {snapshot_view: below}\n", "unknown view 'below'", 14},
      {"outputs_snapshot_after_end", b + "outputs: {snapshots: [0.5]}\n", "must lie in [0, 0.001]", 14},
      {"time_step_text", replace(b, "  duration: 0.001", "  duration: 0.001\n  time_step: soon"),
       "expected a number, got 'soon'", 3},
      // A key written twice in one map: the first silently won.
      {"duplicate_duration", replace(b, "  duration: 0.001", "  duration: 0.001\n  duration: 0.002"),
       "'simulation.duration': the key 'duration' is given twice in the same map (lines 2 and 3)", 3},
      {"duplicate_section", b + "contact: {law: hertz}\ncontact: {law: linear}\n",
       "'contact': the key 'contact' is given twice in the same map (lines 14 and 15)", 15},
      {"duplicate_flow_key", replace(b, "radius: 0.01}", "radius: 0.01, radius: 0.02}"),
       "'templates.ball.sphere.radius': the key 'radius' is given twice", 9},
      {"duplicate_template",
       replace(b, "  ball: {material: glass, sphere: {radius: 0.01}}",
               "  ball: {material: glass, sphere: {radius: 0.01}}\n  ball: {material: glass, sphere: {radius: 0.02}}"),
       "'templates.ball': the key 'ball' is given twice in the same map (lines 9 and 10)", 10},
      {"duplicate_in_list_item", replace(b, "{template: ball, position: [0, 0, 0.02]}",
                                         "{template: ball, position: [0, 0, 0.02], position: [0, 0, 0.05]}"),
       "'particles.0.position': the key 'position' is given twice", 13},
      // Runs that would do nothing or never end: the step count against the duration.
      {"duration_below_one_step", replace(b, "  duration: 0.001", "  duration: 1.0e-10\n  time_step: 1.0e-9"),
       "'simulation.duration': the duration 1e-10 s is shorter than one time step (1e-09 s, simulation.time_step)", 2},
      {"duration_below_auto_step", replace(b, "  duration: 0.001", "  duration: 1.0e-12"),
       "is shorter than one time step", 2},
      {"time_step_tiny", replace(b, "  duration: 0.001", "  duration: 0.001\n  time_step: 1.0e-300"),
       "'simulation.time_step': 0.001 s at a time step of 1e-300 s (simulation.time_step) is 1e+297 steps, more than "
       "the 1e+10 a run may take",
       3},
      {"duration_too_many_steps", replace(b, "  duration: 0.001", "  duration: 100000\n  time_step: 5.0e-9"),
       "is 2e+13 steps, more than the 1e+10", 3},
      {"density_tiny_auto_step", replace(b, "density: 2800", "density: 1.0e-300"),
       "'simulation.duration': 0.001 s at a time step of", 2},
      {"linear_stiffness_huge_auto_step",
       replace(b, "friction: 0.3}", "friction: 0.3, normal_stiffness: 1.0e300}") + "contact: {law: linear}\n",
       "chosen automatically", 2},
      // Errors that named no file, key or line.
      {"preset_unknown", b + "presets: [J-99]\n", "'presets.0': unknown soybean variety 'J-99'", 14},
      {"motion_negative_distance",
       replace(b, "material: glass}\nparticles", "material: glass, motion: {velocity: [0, 0, 1], distance: -1 mm}}\nparticles"),
       "'walls.0.motion.distance': the distance must not be negative", 11},
      {"motion_segments_overlap",
       replace(b, "material: glass}\nparticles",
               "material: glass, motion: [{start: 0, end: 1, velocity: [0, 0, 1]}, {start: 0.5, end: 2, velocity: [0, 0, 1]}]}\nparticles"),
       "'walls.0.motion': motion segments overlap in time", 11},
      {"oscillation_with_a_velocity",
       replace(b, "material: glass}\nparticles",
               "material: glass, motion: {frequency: 20, amplitude: [0, 0, 1 mm], velocity: [0, 0, 1]}}\nparticles"),
       "'walls.0.motion.velocity': an oscillation (frequency or period) has no constant velocity", 11},
      {"oscillation_without_amplitude",
       replace(b, "material: glass}\nparticles", "material: glass, motion: {frequency: 20}}\nparticles"),
       "'walls.0.motion': an oscillation needs an 'amplitude'", 11},
      {"oscillation_frequency_and_period",
       replace(b, "material: glass}\nparticles",
               "material: glass, motion: {frequency: 20, period: 0.05, amplitude: [0, 0, 1 mm]}}\nparticles"),
       "'walls.0.motion': give the oscillation's frequency or its period, not both", 11},
      {"oscillation_negative_frequency",
       replace(b, "material: glass}\nparticles", "material: glass, motion: {frequency: -5, amplitude: [0, 0, 1 mm]}}\nparticles"),
       "'walls.0.motion.frequency'", 11},
      {"oscillation_angular_without_axis",
       replace(b, "material: glass}\nparticles", "material: glass, motion: {frequency: 5, angular_amplitude_deg: 3}}\nparticles"),
       "'walls.0.motion.angular_amplitude_deg': an angular oscillation needs a non-zero 'axis'", 11},
      {"oscillation_axis_without_angle",
       replace(b, "material: glass}\nparticles",
               "material: glass, motion: {frequency: 5, amplitude: [1 mm, 0, 0], axis: [0, 1, 0]}}\nparticles"),
       "'walls.0.motion': 'axis' and 'angular_phase_deg' belong to an angular oscillation", 11},
      {"oscillation_bad_phase",
       replace(b, "material: glass}\nparticles",
               "material: glass, motion: {frequency: 5, amplitude: [1 mm, 0, 0], phase_deg: [0, 90]}}\nparticles"),
       "'walls.0.motion.phase_deg': expected one phase for the three axes", 11},
      {"missing_pair_named_at_the_template",
       replace(b, "interactions:\n  - {materials: [glass, glass], restitution: 0.5, friction: 0.3}\n", ""),
       "'templates.ball.material': no interaction coefficients for the material pair glass - glass (template 'ball' "
       "meets itself)",
       7},
      {"missing_wall_pair",
       replace(replace(b, "poisson_ratio: 0.2}", "poisson_ratio: 0.2}\n  steel: {density: 7850, youngs_modulus: 2e11, poisson_ratio: 0.3}"),
               "normal: [0, 0, 1], material: glass}", "normal: [0, 0, 1], material: steel}"),
       "no interaction coefficients for the material pair glass - steel (template 'ball' meets wall 'floor')", 10},
      // A key read through a `where` text was placed at its map's line (9), not its own.
      {"template_unit_on_its_own_line",
       replace(b, "  ball: {material: glass, sphere: {radius: 0.01}}",
               "  ball:\n    material: glass\n    unit: inch\n    spheres: [[0, 0, 0, 0.01]]"),
       "'templates.ball.unit': unknown length unit 'inch'", 11},
      {"csv_without_unit", replace(b, "ball: {material: glass, sphere: {radius: 0.01}}",
                                   "ball: {material: glass, spheres_csv: clump.csv}"),
       "'templates.ball.spheres_csv': a sphere table needs its unit", 9},
      // sinks
      {"sinks_not_list", b + "sinks: {drain: 1}\n", "expected a list", 14},
      {"sink_without_shape", b + "sinks:\n  - {name: drain}\n", "a sink needs 'plane", 15},
      {"sink_plane_and_box", b + "sinks:\n  - {plane: {point: [0, 0, 0], normal: [0, 0, 1]}, box: {lo: [0, 0, 0], hi: [1, 1, 1]}}\n",
       "either a plane or a box", 15},
      {"sink_zero_normal", b + "sinks:\n  - {plane: {point: [0, 0, 0], normal: [0, 0, 0]}}\n", "must not be zero", 15},
      {"sink_plane_missing_point", b + "sinks:\n  - {plane: {normal: [0, 0, 1]}}\n", "missing required key 'point'", 15},
      {"sink_box_inverted", b + "sinks:\n  - {box: {lo: [0, 0, 0], hi: [1, -1, 1]}}\n", "hi > lo", 15},
      {"sink_unknown_key", b + "sinks:\n  - {plane: {point: [0, 0, 0], normal: [0, 0, 1]}, radius: 2}\n",
       "unknown key 'radius'", 15},
      {"sink_plane_with_pose",
       b + "sinks:\n  - {plane: {point: [0, 0, 0], normal: [0, 0, 1]}, pose: {translation: [0, 0, 1]}}\n",
       "a plane sink has no pose", 15},
      // regions
      {"region_inverted", b + "regions:\n  - {name: z1, lo: [0, 0, 0], hi: [0, 1, 1]}\n", "hi > lo", 15},
      {"region_missing_hi", b + "regions:\n  - {name: z1, lo: [0, 0, 0]}\n", "missing required key 'hi'", 15},
      {"region_name_twice",
       b + "regions:\n  - {name: z1, lo: [0, 0, 0], hi: [1, 1, 1]}\n  - {name: z1, lo: [1, 0, 0], hi: [2, 1, 1]}\n",
       "used twice", 16},
      {"region_named_like_a_sink",
       b + "sinks:\n  - {name: z1, plane: {point: [0, 0, 0], normal: [0, 0, 1]}}\nregions:\n  - {name: z1, lo: [0, 0, 0], hi: [1, 1, 1]}\n",
       "used twice", 17},
      {"region_reserved_name", b + "regions:\n  - {name: time, lo: [0, 0, 0], hi: [1, 1, 1]}\n", "reserved", 15},
      {"region_name_with_comma", b + "regions:\n  - {name: \"a,b\", lo: [0, 0, 0], hi: [1, 1, 1]}\n", "commas", 15},
      {"region_bad_rotation",
       b + "regions:\n  - {lo: [0, 0, 0], hi: [1, 1, 1], pose: {rotation: {axis: [0, 0, 0], angle_deg: 3}}}\n",
       "must not be zero", 15},
      {"region_times_without_regions", b + "outputs: {regions: 0.01}\n", "no regions or sinks to count", 14},
      {"region_time_after_end", b + "regions:\n  - {lo: [0, 0, 0], hi: [1, 1, 1]}\noutputs: {regions: [0.5]}\n",
       "must lie in [0, 0.001]", 16},
      // factories
      {"factory_missing_count", b + "factories:\n  - {template: ball, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]}}\n",
       "missing required key 'count'", 15},
      {"factory_unknown_template",
       b + "factories:\n  - {template: bean, count: 3, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]}}\n",
       "no template named 'bean'", 15},
      {"factory_negative_rate",
       b + "factories:\n  - {template: ball, count: 3, rate: -5, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]}}\n",
       "must not be negative", 15},
      {"factory_rate_region_too_small",
       b + "factories:\n  - {template: ball, count: 3, rate: 5, region: {lo: [0, 0, 0.1], hi: [0.01, 1, 1]}}\n",
       "too small for one particle", 15},
      {"factory_region_too_small",
       b + "factories:\n  - {template: ball, count: 50, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n",
       "factory", 15},
      // More bodies than the engine holds: refused at the count that crosses the limit, before
      // any is made (it died of std::bad_alloc, or after 4 GB, naming no key).
      {"factories_beyond_body_limit", b + "factories:\n" + "  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n  - {template: ball, count: 2000000, method: lattice, region: {lo: [0, 0, 0.1], hi: [0.05, 0.05, 0.15]}}\n",
       "'factories.8.count': with this factory the scenario has 18000001 bodies", 23},
      // Absurd start speeds: a particle moving more than a quarter of its radius per step was
      // reported later as a blow-up blaming the time step.
      {"particle_speed_absurd", replace(b, "position: [0, 0, 0.02]}", "position: [0, 0, 0.02], velocity: [0, 0, -1.0e6]}"),
       "'particles.0.velocity': at this speed the particle moves", 13},
      {"particle_spin_absurd",
       replace(b, "position: [0, 0, 0.02]}", "position: [0, 0, 0.02], angular_velocity: [1.0e9, 0, 0]}"),
       "'particles.0.angular_velocity': at this speed the particle moves", 13},
      {"factory_speed_absurd",
       b + "factories:\n  - {template: ball, count: 3, velocity: [0, 0, -1.0e5], region: {lo: [0, 0, 0.1], hi: [1, 1, 1]}}\n",
       "'factories.0.velocity': at this speed the particle moves", 15},
      // A rate factory whose first particle comes after the end inserted nothing, silently.
      {"factory_start_after_end",
       b + "factories:\n  - {template: ball, count: 3, rate: 5, start: 0.5, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]}}\n",
       "'factories.0.start': the factory's first particle would come at 0.5 s, not before the end of the run", 15},
      {"vtk_contacts_without_vtk", b + "outputs: {vtk_contacts: true}\n",
       "'outputs.vtk_contacts': the contact network is written with each VTK frame: give outputs.vtk an interval too",
       14},
      {"walls_output_without_walls",
       replace(b, "walls:\n  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: glass}\n", "") +
           "outputs: {walls: 0.01}\n",
       "'outputs.walls': there are no walls to report", 12},
      // A flat wall's belt speed with a part along its normal: only the tangential part would act.
      {"belt_through_its_plane",
       replace(b, "normal: [0, 0, 1], material: glass}", "normal: [0, 0, 1], material: glass, surface_velocity: [0.1, 0, 0.2]}"),
       "'walls.0.surface_velocity': a belt's surface moves in the wall's surface, but 0.2 m/s of this one is along "
       "the wall's normal", 11},
      {"belt_not_a_vector",
       replace(b, "normal: [0, 0, 1], material: glass}", "normal: [0, 0, 1], material: glass, surface_velocity: 0.3}"),
       "'walls.0.surface_velocity'", 11},
      // Size distributions: a sphere template has no dimensions to sample (only a scale), and the
      // sampler's own limits are named at their keys (they named neither file nor key).
      {"size_by_dimensions_without_model",
       b + "factories:\n  - {template: ball, count: 3, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]},\n"
           "     size_distribution: {relative_sd: 0.05, by: dimensions}}\n",
       "'factories.0.size_distribution.by': sampled dimensions need a model template ('ball' has no 'model')", 16},
      {"size_by_unknown",
       b + "factories:\n  - {template: ball, count: 3, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]},\n"
           "     size_distribution: {by: volume}}\n",
       "'factories.0.size_distribution.by': unknown size distribution 'volume' (use dimensions or scale)", 16},
      {"size_spread_reaches_zero",
       b + "factories:\n  - {template: ball, count: 3, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]},\n"
           "     size_distribution: {relative_sd: 0.2, truncation_sd: 4.5}}\n",
       "'factories.0.size_distribution.truncation_sd': relative_sd x truncation_sd is 0.9: it must be below 0.9", 16},
      {"size_truncation_too_tight",
       b + "factories:\n  - {template: ball, count: 3, region: {lo: [0, 0, 0.1], hi: [1, 1, 1]},\n"
           "     size_distribution: {truncation_sd: 0.2}}\n",
       "'factories.0.size_distribution.truncation_sd': must be at least 0.5", 16},
      // Small messages that said the wrong thing: an overflowing radius was "mass must be > 0 (got
      // inf)" at the template; a key twice on one line was "lines 9 and 9".
      {"radius_overflows", replace(b, "radius: 0.01", "radius: 1e300"),
       "'templates.ball.sphere.radius': the radius 1e+300 m is too large", 9},
      {"duplicate_key_on_one_line", replace(b, "radius: 0.01}", "radius: 0.01, radius: 0.02}"),
       "the key 'radius' is given twice in the same map (twice on line 9, at columns 36 and 50)", 9},
      {"box_corner_bad_unit", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                                      "type: box, lo: [\"-50 inch\", 0, 0], hi: [1, 1, 1]"),
       "'walls.0.lo.0': unknown length unit 'inch'", 11},
      {"box_corner_two_values", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                                        "type: box, lo: [0, 0], hi: [1, 1, 1]"),
       "'walls.0.lo': expected a list of three lengths", 11},
      // A text of blanks was read as the number 0.
      {"number_blank_text", replace(b, "gravity: [0, 0, -9.81]", "gravity: [0, '  ', -9.81]"),
       "'simulation.gravity.1': expected a number, got '  '", 3},
      // A value of 100 000 characters was quoted whole: one 100 KB line of error.
      {"long_value_is_cut", replace(b, "duration: 0.001", "duration: " + std::string(100000, 'x')),
       "expected a number, got '" + std::string(60, 'x') + "... (100000 characters)'", 2},
      {"long_unknown_key_is_cut", replace(b, "  duration: 0.001", "  duration: 0.001\n  " + std::string(1000, 'k') + ": 1"),
       "'simulation." + std::string(60, 'k') + "... (1000 characters)': unknown key '" + std::string(60, 'k') +
           "... (1000 characters)'",
       3},
      // yaml-cpp says "bad file" when its recursion limit is reached.
      {"yaml_nested_too_deeply", "simulation: " + std::string(5000, '[') + std::string(5000, ']') + "\n",
       "broken.yaml:1: YAML nested too deeply", 1},
      {"plate_too_many_holes", replace(b, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                                       "type: perforated_plate, length: 0.1, width: 0.05, hole_diameter: 0.05 mm, "
                                       "pitch: 0.1 mm, lattice: square"),
       "more than the 200000 a plate may have", 11},
  };
}

}  // namespace

class BrokenConfig : public ::testing::TestWithParam<BrokenCase> {};

TEST_P(BrokenConfig, GivesAClearError) {
  const BrokenCase& c = GetParam();
  try {
    load_scenario_text(c.text, "broken.yaml");
    FAIL() << c.name << ": no error for\n" << c.text;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": message was: " << msg;
    EXPECT_NE(msg.find("broken.yaml"), std::string::npos) << c.name << ": no file name in: " << msg;
    if (c.line > 0)
      EXPECT_NE(msg.find("broken.yaml:" + std::to_string(c.line)), std::string::npos)
          << c.name << ": expected line " << c.line << " in: " << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BrokenConfig, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(BrokenConfig, ThereAreAtLeastThirtyCases) { EXPECT_GE(cases().size(), 30u); }

TEST(BrokenConfig, BaseConfigIsValid) {
  Scenario sc = load_scenario_text(kBase, "base.yaml");
  EXPECT_EQ(sc.sim->bodies().size(), 1u);
}

// A section header whose entries are all commented out is an empty section, not an error.
TEST(BrokenConfig, ASectionWithNoEntriesIsEmpty) {
  Scenario sc = load_scenario_text(std::string(kBase) + "outputs:\n  # trajectory_interval: 0.01\nsinks:\n",
                                   "base.yaml");
  EXPECT_EQ(sc.sim->bodies().size(), 1u);
  EXPECT_EQ(sc.outputs.trajectory_interval, 0.0);
}

// Box corners took only plain numbers ("-50 mm" was "expected a number") where every other
// length takes a unit: walls, regions, sinks and factory regions now take both.
// Lists of aliases of lists, each ten times the one before ("billion laughs"): the check for
// keys written twice walked every alias of a list again, 10^24 visits, and the load never ended.
// Each list is now checked once, as maps were; the unknown key is the error, at once.
TEST(BrokenConfig, AliasesOfAliasesOfListsLoadAtOnce) {
  std::string bomb = "lol0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 25; ++i) {
    bomb += fmt::format("lol{}: &a{} [", i, i);
    for (int k = 0; k < 10; ++k) bomb += fmt::format("{}*a{}", k ? ", " : "", i - 1);
    bomb += "]\n";
  }
  const auto t0 = std::chrono::steady_clock::now();
  try {
    load_scenario_text(std::string(kBase) + bomb, "bomb.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bomb.yaml:14: 'lol0': unknown key 'lol0'"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  // An alias of a list where one is wanted still works, as an alias of a map does.
  Scenario sc = load_scenario_text(replace(replace(kBase, "gravity: [0, 0, -9.81]", "gravity: &g [0, 0, -9.81]"),
                                           "position: [0, 0, 0.02]}", "position: [0, 0, 0.02], velocity: *g}"),
                                   "alias.yaml");
  EXPECT_EQ(sc.sim->bodies().size(), 1u);
}

TEST(BrokenConfig, BoxCornersTakeLengthsWithUnits) {
  std::string text = replace(kBase, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]",
                             "type: box, lo: [\"-50 mm\", -0.05, 0], hi: [\"5 cm\", 0.05, \"0.1 m\"]");
  text += "regions:\n  - {name: zone, lo: [\"-10 mm\", \"-1 cm\", 0], hi: [\"10 mm\", \"1 cm\", \"30 mm\"]}\n";
  text += "sinks:\n  - {name: bin, box: {lo: [\"-10 mm\", \"-10 mm\", \"-40 mm\"], hi: [\"10 mm\", \"10 mm\", \"-20 mm\"]}}\n";
  text += "factories:\n  - {template: ball, count: 2, region: {lo: [\"-40 mm\", \"-40 mm\", \"40 mm\"], hi: [\"40 mm\", "
          "\"40 mm\", \"90 mm\"]}}\n";
  const Scenario sc = load_scenario_text(text, "units.yaml");
  EXPECT_EQ(sc.resolved["walls"][0]["lo"], nlohmann::ordered_json::parse("[-0.05, -0.05, 0]"));
  EXPECT_EQ(sc.resolved["walls"][0]["hi"], nlohmann::ordered_json::parse("[0.05, 0.05, 0.1]"));
  ASSERT_EQ(sc.regions.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.regions[0].box.lo.x(), -0.01);
  EXPECT_DOUBLE_EQ(sc.regions[0].box.hi.z(), 0.03);
  ASSERT_EQ(sc.sinks.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.sinks[0].box.box.lo.z(), -0.04);
  EXPECT_EQ(sc.sim->bodies().size(), 3u);
}

TEST(BrokenConfig, OverrideOfAMissingListIndexIsAnError) {
  EXPECT_THROW(load_scenario_text(kBase, "base.yaml", {{"particles.5.velocity", "[0, 0, 1]"}}), Error);
}

// A bad value from --set has no line in the file: the message names the override instead
// (it said "base.yaml:1", a line that holds something else).
TEST(BrokenConfig, ABadOverrideIsNamedAsTheOverride) {
  auto message_of = [](const std::vector<std::pair<std::string, std::string>>& overrides) {
    try {
      load_scenario_text(kBase, "base.yaml", overrides);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string bad_number = message_of({{"simulation.duration", "abc"}});
  EXPECT_NE(bad_number.find("base.yaml, --set simulation.duration=abc: 'simulation.duration': expected a number"),
            std::string::npos)
      << bad_number;
  // Inside an overridden subtree, and an unknown key brought in by an override.
  const std::string inside = message_of({{"walls.0", "{name: floor, type: plane, normal: [0, 0, 0], material: glass}"}});
  EXPECT_NE(inside.find("--set walls.0="), std::string::npos) << inside;
  EXPECT_NE(inside.find("'walls.0.normal': the normal must not be zero"), std::string::npos) << inside;
  // Keys whose readers take a `where` text (materials, units): named as the override too (they
  // said "base.yaml:9" and "base.yaml:11", the lines of their template and wall).
  const std::string material = message_of({{"templates.ball.material", "wood"}});
  EXPECT_NE(material.find("base.yaml, --set templates.ball.material=wood: 'templates.ball.material': unknown material"),
            std::string::npos)
      << material;
  const std::string wall_material = message_of({{"walls.0.material", "wood"}});
  EXPECT_NE(wall_material.find("base.yaml, --set walls.0.material=wood: 'walls.0.material': unknown material"),
            std::string::npos)
      << wall_material;
  const std::string unknown = message_of({{"simulation.durtion", "1"}});
  EXPECT_NE(unknown.find("--set simulation.durtion=1: 'simulation.durtion': unknown key"), std::string::npos) << unknown;
  // The bad one of two overrides; a value from the file next to an override keeps its line.
  const std::string from_file = message_of({{"simulation.duration", "0.002"}, {"materials.glass.density", "-1"}});
  EXPECT_NE(from_file.find("--set materials.glass.density=-1"), std::string::npos) << from_file;
  const std::string line_kept = [&] {
    try {
      load_scenario_text(replace(kBase, "density: 2800", "density: -1"), "base.yaml", {{"simulation.duration", "0.002"}});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  }();
  EXPECT_NE(line_kept.find("base.yaml:5: 'materials.glass.density'"), std::string::npos) << line_kept;
}

// Overrides that cannot be applied: into a single value (it was yaml-cpp's "operator[] call on
// a scalar", exit 3), a negative index ("index 18446744073709551615"), an empty value (reported
// as a missing key at a line of the file).
TEST(BrokenConfig, AnOverrideThatCannotBeAppliedIsNamed) {
  auto message_of = [](const std::string& key, const std::string& value) {
    try {
      load_scenario_text(kBase, "base.yaml", {{key, value}});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string into_scalar = message_of("simulation.duration.x", "1");
  EXPECT_NE(into_scalar.find("base.yaml, --set simulation.duration.x=1: 'simulation.duration.x': "
                             "'simulation.duration' is a single value, not a section"),
            std::string::npos)
      << into_scalar;
  const std::string negative = message_of("particles.-1.velocity", "[0, 0, 1]");
  EXPECT_NE(negative.find("base.yaml, --set particles.-1.velocity=[0, 0, 1]: 'particles.-1': 'particles' is a list: "
                          "'-1' is not an index"),
            std::string::npos)
      << negative;
  EXPECT_EQ(negative.find("18446744073709551615"), std::string::npos) << negative;
  const std::string beyond = message_of("particles.5.velocity", "[0, 0, 1]");
  EXPECT_NE(beyond.find("--set particles.5.velocity=[0, 0, 1]: 'particles.5': index 5 is beyond the list"),
            std::string::npos)
      << beyond;
  const std::string last_not_index = message_of("particles.x", "1");
  EXPECT_NE(last_not_index.find("'particles.x': 'particles' is a list: 'x' is not an index"), std::string::npos)
      << last_not_index;
  const std::string empty = message_of("simulation.duration", "");
  EXPECT_NE(empty.find("base.yaml, --set simulation.duration=: 'simulation.duration': the value is empty"),
            std::string::npos)
      << empty;
  const std::string dots = message_of("simulation..duration", "1");
  EXPECT_NE(dots.find("empty key in the dotted path"), std::string::npos) << dots;
  const std::string bad_yaml = message_of("simulation.duration", "[1");
  EXPECT_NE(bad_yaml.find("base.yaml, --set simulation.duration=[1: 'simulation.duration': the value is not valid YAML"),
            std::string::npos)
      << bad_yaml;
  // A key twice in the value kept the first silently (the file's own check did not see it).
  const std::string twice = message_of("templates.ball.sphere", "{radius: 2 mm, radius: 3 mm}");
  EXPECT_NE(twice.find("base.yaml, --set templates.ball.sphere={radius: 2 mm, radius: 3 mm}: "
                       "'templates.ball.sphere.radius': the key 'radius' is given twice in the same map (at columns 2 "
                       "and 16); remove one"),
            std::string::npos)
      << twice;
  // A list item of a list the config does not have: named as the override (it was "base.yaml:
  // 'sinks': expected a list", which did not say that the override made it a map).
  const std::string no_list = message_of("sinks.0.name", "drain");
  EXPECT_NE(no_list.find("base.yaml, --set sinks.0.name=drain: 'sinks.0': the config has no 'sinks', so it has no item 0"),
            std::string::npos)
      << no_list;
  // Still fine: a new key in a new section, a list item by index.
  EXPECT_NO_THROW(load_scenario_text(kBase, "base.yaml", {{"outputs.directory", "elsewhere"}}));
  EXPECT_NO_THROW(load_scenario_text(kBase, "base.yaml", {{"particles.0.velocity", "[0, 0, 1]"}}));
}

// A missing or unreadable STL is named at the key that names it.
TEST(BrokenConfig, AMissingStlIsNamedAtItsFileKey) {
  try {
    load_scenario_text(replace(kBase, "type: plane, point: [0, 0, 0], normal: [0, 0, 1]", "type: stl, file: nope.stl"),
                       "broken.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("broken.yaml:11: 'walls.0.file': STL file"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nope.stl"), std::string::npos) << msg;
  }
}

// Sphere tables whose numbers are far beyond a particle (a wrong unit, a mistyped exponent) said
// "mass properties did not converge to 0.0002 by 3072 cells" or "principal moments of inertia
// must be > 0" at the template, naming neither the table nor what was wrong with it.
TEST(BrokenConfig, ASphereTableBeyondTheMassComputationIsNamedAtItsKey) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "soydem_table_sizes";
  fs::create_directories(dir);
  for (const char* rows : {"0,0,0,1e100\n", "0,0,0,1e-300\n", "1e300,0,0,1\n1e300,0,0,1.5\n"}) {
    const std::string csv = (dir / "t.csv").string();
    std::ofstream(csv) << rows;
    try {
      load_scenario_text(replace(kBase, "sphere: {radius: 0.01}", "spheres_csv: '" + csv + "', unit: mm"), "broken.yaml");
      FAIL() << rows << ": no error";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("broken.yaml:9: 'templates.ball.spheres_csv': sphere table '" + csv + "': mass properties"),
                std::string::npos)
          << msg;
      EXPECT_NE(msg.find("radii"), std::string::npos) << msg;
    }
  }
  try {
    load_scenario_text(replace(kBase, "sphere: {radius: 0.01}", "spheres: [[0, 0, 0, 1e100]]"), "broken.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.yaml:9: 'templates.ball.spheres': mass properties: the sizes are beyond"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

// A scenario path that is a directory said "a scenario must be a YAML map"; a missing one said
// "cannot open the scenario file", not why. The scenario, STL and sphere table readers read
// through one io::read_whole_file and say it the same way.
TEST(BrokenConfig, AScenarioThatIsNoFileIsNamedAsSuch) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "soydem_scenario_dir";
  fs::create_directories(dir);
  const std::string missing = (dir / "no_such.yaml").string();
  for (const auto& [path, expect] :
       {std::pair{dir.string(), "scenario file '" + dir.string() + "': is a directory"},
        std::pair{std::string("/dev/zero"), std::string("scenario file '/dev/zero': is a device, not a regular file")},
        std::pair{missing, "scenario file '" + missing + "': cannot open it: No such file or directory"}}) {
    try {
      load_scenario_file(path);
      FAIL() << path << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  }
}

TEST(BrokenConfig, CliExitsWithStatusTwoAndNamesTheFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "soydem_broken_cli";
  fs::create_directories(dir);
  const fs::path cfg = dir / "broken.yaml";
  std::ofstream(cfg) << replace(kBase, "density: 2800", "density: -1");
  const std::string cmd = std::string(SOYDEM_BINARY) + " run " + cfg.string() + " --out " + (dir / "out").string() +
                          " --quiet > " + (dir / "log.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream log(dir / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("error: "), std::string::npos) << text;
  EXPECT_NE(text.find("broken.yaml:5"), std::string::npos) << text;
  EXPECT_NE(text.find("materials.glass.density"), std::string::npos) << text;
}

// A scenario that needs more memory than the process may have: it died of std::bad_alloc part-way
// through placing its particles (14 million spheres, 26 GB). The estimate refuses it before any
// body is made, here under a 3 GB limit (ulimit -v) for 2 million spheres (about 3.9 GB).
TEST(BrokenConfig, ScenarioBeyondTheMemoryIsRefusedBeforeAnyBodyIsMade) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space at start: a program "
                  "built with it cannot run under ulimit -v";
#endif
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "soydem_broken_memory";
  fs::create_directories(dir);
  const fs::path cfg = dir / "big.yaml";
  std::ofstream(cfg) << replace(kBase, "particles:\n  - {template: ball, position: [0, 0, 0.02]}\n",
                                "factories:\n"
                                "  - {template: ball, count: 1000000, method: lattice, region: {lo: [-5, -5, 0.1], hi: [5, 5, 10]}}\n"
                                "  - {template: ball, count: 1000000, method: lattice, region: {lo: [-5, -5, 11], hi: [5, 5, 20]}}\n");
  const std::string cmd = "ulimit -v 3000000; timeout 120 " + std::string(SOYDEM_BINARY) + " run " + cfg.string() +
                          " --out " + (dir / "out").string() + " --quiet > " + (dir / "log.txt").string() + " 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(("bash -c '" + cmd + "'").c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(status));
  std::ifstream log(dir / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_EQ(WEXITSTATUS(status), 2) << text;
  EXPECT_NE(text.find("error: " + cfg.string() + ":14: 'factories.1.count': 2000000 bodies of 2000000 spheres in all "
                      "(listed particles and factory counts so far) need about 3.9 GB of memory"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("more than the 3.1 GB the process may use (ulimit -v)"), std::string::npos) << text;
  EXPECT_LT(s, 20.0) << "refused only after " << s << " s";
}
