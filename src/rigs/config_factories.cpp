// The `factories:` section: particles placed without overlap in a box region (random
// sequential addition or a jittered lattice), optionally each with its own size: a model
// template rebuilt at a seed size drawn from the size distribution, or any template grown as a
// whole by a drawn factor.
#include "rigs/config_sections.hpp"

#include "soydem/factory.hpp"
#include "soydem/io/text.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <algorithm>

namespace soydem::rigs_internal {

void build_factories(const ConfigNode& factories, const std::optional<ConfigNode>& templates, Scenario& sc,
                     const std::map<std::string, int>& template_index) {
  Simulation& sim = *sc.sim;
  int k = 0;
  for (const auto& f : factories.items()) {
    f.check_keys({"name", "template", "count", "region", "method", "gap", "seed", "size_distribution", "velocity",
                  "rate", "start"});
    const std::string name = f.string("name", fmt::format("factory{}", k++));
    const std::string tn = f.string("template");
    auto it = template_index.find(tn);
    if (it == template_index.end()) f.at("template").fail(fmt::format("no template named '{}'", tn));
    if (!f.has("count")) f.fail("missing required key 'count'");
    const long long count = f.integer("count", 0, 1, 2000000);
    const ConfigNode region = f.at("region");
    region.check_keys({"lo", "hi"});
    Aabb box;
    box.lo = region.length_vec3("lo");
    box.hi = region.length_vec3("hi");
    if (!((box.hi - box.lo).array() > 0).all()) region.fail("the region needs hi > lo in x, y and z");
    for (const std::string& w : walls_cutting_region(box, sim.wall_groups()))
      sc.warnings.push_back(fmt::format(
          "{}: '{}': the region of factory '{}' sticks out through a wall: {}; particles are placed anywhere in the "
          "region clear of the walls, so also outside the container: move the region inside the walls",
          region.where(), region.path(), name, w));
    PlacementRequest req;
    req.region = box;
    req.walls = &sim.wall_groups();
    req.seed = static_cast<std::uint64_t>(f.integer("seed", static_cast<long long>(sc.seed), 0, (1ll << 62)));
    const std::string method = f.string("method", "random");
    if (method == "random") req.method = PlacementMethod::Random;
    else if (method == "lattice") req.method = PlacementMethod::Lattice;
    else f.at("method").fail(fmt::format("unknown placement method '{}' (use random or lattice)", method));
    req.gap = f.number("gap", 0.0);
    if (req.gap < 0) f.at("gap").fail("must not be negative");
    req.what = fmt::format("factory '{}' ({})", name, f.where());
    const Vec3 velocity = f.vec3("velocity", Vec3::Zero());
    // rate 0 (the default): all at once, now; else during the run, from `start` on.
    const double rate = f.number("rate", 0.0);
    if (rate < 0) f.at("rate").fail("must not be negative (0: all particles at the start)");
    const double start = f.number("start", 0.0);
    if (start < 0) f.at("start").fail("must not be negative");
    if (start > 0 && rate == 0) f.at("start").fail("a start time needs a rate (particles per second)");
    // The first particle comes at `start`: at or after the end, the factory would insert nothing.
    if (rate > 0 && start >= sc.duration)
      f.at("start").fail(fmt::format("the factory's first particle would come at {} s, not before the end of the run "
                                     "(simulation.duration: {} s): it would insert nothing",
                                     start, sc.duration));

    // One template per particle when sizes are sampled, else the named template for all.
    std::vector<int> tmpl(static_cast<std::size_t>(count), it->second);
    if (auto sd = f.find("size_distribution")) {
      sd->check_keys({"relative_sd", "truncation_sd", "by"});
      // A model template is rebuilt at a sampled L, W, T (by: dimensions, its default); any
      // template can instead be grown as a whole by a sampled factor (by: scale).
      const bool is_model = templates && templates->has(tn) && templates->at(tn).has("model");
      const std::string by = sd->string("by", is_model ? "dimensions" : "scale");
      if (by != "dimensions" && by != "scale")
        sd->at("by").fail(fmt::format("unknown size distribution '{}' (use dimensions or scale)", shown(by)));
      if (by == "dimensions" && !is_model)
        sd->at("by").fail(fmt::format("sampled dimensions need a model template ('{}' has no 'model'): use 'by: "
                                      "scale' to grow the whole particle by a sampled factor",
                                      shown(tn)));
      const double relative_sd = sd->number("relative_sd", SizeDistribution{}.relative_sd);
      const double truncation_sd = sd->positive("truncation_sd", SizeDistribution{}.truncation_sd);
      if (!(relative_sd >= 0 && relative_sd <= kMaxRelativeSd))
        sd->at("relative_sd").fail(fmt::format("must lie in [0, {:g}]", kMaxRelativeSd));
      // The sampler's own limits, named here at their keys (its error named neither file nor key).
      if (truncation_sd < kMinTruncationSd)
        sd->at("truncation_sd").fail(fmt::format("must be at least {:g} (standard deviations)", kMinTruncationSd));
      if (relative_sd * truncation_sd >= kMaxSpreadReach)
        sd->at(sd->has("truncation_sd") ? "truncation_sd" : "relative_sd")
            .fail(fmt::format("relative_sd x truncation_sd is {:g}: it must be below {:g}, so that every sampled size "
                              "stays above a tenth of the template's",
                              relative_sd * truncation_sd, kMaxSpreadReach));
      if (by == "scale") {
        // The named template itself, scaled: copied first, as add_template grows the table.
        const BodyTemplate base = sim.templates()[it->second];
        ScaleSampler sampler(relative_sd, truncation_sd, req.seed ^ 0x5eedULL);
        for (long long i = 0; i < count; ++i) {
          BodyTemplate bt = scaled_template(base, sampler.next());
          bt.name = fmt::format("{}#{}", tn, i);
          tmpl[static_cast<std::size_t>(i)] = sim.add_template(std::move(bt));
        }
      } else {
        const ConfigNode t = templates->at(tn);
        // Copied, not a reference into the template table: add_template below grows it (valgrind
        // found the loop reading the material from the table's freed block).
        const int material = sim.templates()[it->second].material;
        std::string variety;
        SeedSize mean;
        if (t.has("size")) {
          const ConfigNode s = t.at("size");
          mean = {s.length("L"), s.length("W"), s.length("T")};
          check_seed_size(mean, s.where() + ": '" + s.path() + "'");
        } else {
          variety = find_variety(t.string("variety")).name;
          mean = find_variety(variety).size;
        }
        SizeDistribution dist;
        dist.mean = mean;
        dist.relative_sd = relative_sd;
        dist.truncation_sd = truncation_sd;
        const MassConvention conv = parse_mass_convention(t.string("mass_convention", "union"), t.where());
        const double density = sim.materials()[material].density;
        const std::string model = t.string("model");
        SeedSizeSampler sampler(dist, req.seed ^ 0x5eedULL);
        for (long long i = 0; i < count; ++i) {
          const ParticleModel m = build_model(model, sampler.next(), variety);
          BodyTemplate bt = make_body_template(m, density, material, conv, MassOptions::fast());
          bt.name = fmt::format("{}#{}", tn, i);
          tmpl[static_cast<std::size_t>(i)] = sim.add_template(std::move(bt));
        }
      }
    }
    if (rate > 0) {
      TimedFactory tf;
      tf.name = name;
      tf.templates = tmpl;
      tf.region = box;
      tf.velocity = velocity;
      tf.rate = rate;
      tf.start = start;
      tf.gap = req.gap;
      tf.seed = req.seed;
      double r_max = 0;
      for (int t : tmpl) r_max = std::max(r_max, sim.templates()[t].bounding_radius);
      if (!((box.hi - box.lo).array() > 2 * r_max).all())
        region.fail(fmt::format("the region is too small for one particle of bounding radius {:.3g} mm", 1e3 * r_max));
      sc.timed_factories.push_back(std::move(tf));
      continue;
    }
    req.radii.resize(tmpl.size());
    for (std::size_t i = 0; i < tmpl.size(); ++i) req.radii[i] = sim.templates()[tmpl[i]].bounding_radius;
    // Clear of the bodies already there: the listed particles and the earlier factories'.
    const BodyArrays& bodies = sim.bodies();
    req.occupied_centres = bodies.position;
    req.occupied_radii.resize(bodies.size());
    for (std::size_t i = 0; i < bodies.size(); ++i)
      req.occupied_radii[i] = sim.templates()[bodies.template_index[i]].bounding_radius;
    const std::vector<Placement> places = place_particles(req);
    // Placement orientations are uniform, so they can stand for the principal frame directly;
    // the bounding sphere is centred on the centre of mass.
    for (std::size_t i = 0; i < places.size(); ++i)
      sim.add_body(tmpl[i], places[i].position, places[i].orientation, velocity);
  }
}

}  // namespace soydem::rigs_internal
