// Running a scenario: outputs on a schedule, progress, blow-up checks, checkpoints and
// resume, summary.json. docs/running.md describes what a user sees.
#include "soydem/runner.hpp"

#include "soydem/factory.hpp"
#include "soydem/io/csv.hpp"
#include "soydem/io/file_input.hpp"
#include "soydem/io/file_output.hpp"
#include "soydem/io/render.hpp"
#include "soydem/io/text.hpp"
#include "soydem/io/vtk.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <malloc.h>
#include <omp.h>
#include <signal.h>
#include <csignal>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <optional>
#include <random>
#include <sstream>
#include <unordered_map>

namespace soydem {

namespace fs = std::filesystem;

nlohmann::json yaml_to_json(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      nlohmann::json j = nlohmann::json::object();
      for (auto it = node.begin(); it != node.end(); ++it) j[it->first.as<std::string>()] = yaml_to_json(it->second);
      return j;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& n : node) j.push_back(yaml_to_json(n));
      return j;
    }
    case YAML::NodeType::Scalar: {
      const std::string s = node.Scalar();
      if (s == "true") return true;
      if (s == "false") return false;
      std::size_t used = 0;
      try {
        const double v = std::stod(s, &used);
        if (used == s.size() && std::isfinite(v)) return v;
      } catch (...) {
      }
      return s;
    }
    default:
      return nullptr;
  }
}

namespace {

// ---------------------------------------------------------------------------------------
// Small binary helpers for the checkpoint container and the runner's own state.

// FNV-1a, 64 bit: any single changed byte changes the hash (each step is a bijection).
std::uint64_t fnv1a(std::string_view data, std::uint64_t h = 14695981039346656037ull) {
  for (unsigned char c : data) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

struct Bytes {
  std::string buf;
  template <class T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    buf.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put_str(std::string_view s) {
    put(static_cast<std::uint64_t>(s.size()));
    buf += s;
  }
};

struct Reader {
  std::string_view b;
  std::string what;  // names the data in errors
  std::size_t pos = 0;
  template <class T>
  T get() {
    static_assert(std::is_arithmetic_v<T>);
    if (b.size() - pos < sizeof(T)) throw Error(fmt::format("{}: the data ends too early", what));
    T v;
    std::memcpy(&v, b.data() + pos, sizeof v);
    pos += sizeof v;
    return v;
  }
  std::string get_str() {
    const auto n = get<std::uint64_t>();
    if (n > b.size() - pos) throw Error(fmt::format("{}: the data ends too early", what));
    std::string s(b.substr(pos, n));
    pos += n;
    return s;
  }
};

constexpr char kCheckpointMagic[8] = {'S', 'O', 'Y', 'D', 'E', 'M', 'C', 'K'};
// 2: a fifth string, the input files (STL meshes, sphere tables) with their hashes. Version 1
// (without it) is still read.
constexpr std::uint32_t kCheckpointVersion = 2;
constexpr std::uint32_t kOldestCheckpointVersion = 1;

// The input files as stored in a checkpoint: count, then key, path and hash of each.
std::string input_files_bytes(const std::vector<InputFile>& files) {
  Bytes o;
  o.put(static_cast<std::uint64_t>(files.size()));
  for (const InputFile& f : files) {
    o.put_str(f.key);
    o.put_str(f.path);
    o.put(f.hash);
  }
  return o.buf;
}
// 3: walls.csv's schedule and position appended (a checkpoint of an older soydem is refused before
// this is read: its config lacks the keys added since, so its hash differs).
constexpr std::uint32_t kRunnerStateVersion = 3;

// ---------------------------------------------------------------------------------------
// A CSV time series that can be continued after a resume: rows go to "<path>.partial",
// finish() renames it to <path>. Resuming cuts the file back to the byte count the
// checkpoint recorded (rows written after the checkpoint are dropped, the resumed run
// writes them again) and appends.
class SeriesCsv {
 public:
  using Cell = io::CsvWriter::Cell;

  SeriesCsv(fs::path path, std::vector<std::string> header, std::optional<std::uint64_t> resume_bytes,
            std::uint64_t resume_rows)
      : path_(std::move(path)), partial_(path_.string() + ".partial"), header_(std::move(header)) {
    std::string head;
    for (std::size_t c = 0; c < header_.size(); ++c) head += (c ? "," : "") + header_[c];
    head += '\n';
    if (!resume_bytes) {
      open("wb");
      write(head);
      return;
    }
    // Prefer the .partial (a run that crashed after its last checkpoint), then the
    // finished file (a run stopped by a signal).
    std::error_code ec;
    fs::path from;
    for (const fs::path& p : {partial_, path_})
      if (fs::is_regular_file(p, ec) && fs::file_size(p, ec) >= *resume_bytes) {
        from = p;
        break;
      }
    // Read as the scenario's files are (io::read_file_start: only the header, the file may be
    // large), so that a missing, unreadable or non-regular file is named with the reason; a pipe
    // is refused before it is opened (opening one would wait for a writer).
    const io::FileReadLimits regular{true, 0, {}};
    const std::string what = "cannot resume: CSV file";
    if (from.empty()) {
      // Why neither will do: said of the finished file, or of the .partial when only it is there.
      const fs::path& p = fs::exists(partial_, ec) && !fs::exists(path_, ec) ? partial_ : path_;
      io::read_file_start(p.string(), what, 0, regular);
      throw Error(fmt::format("{} '{}': {} bytes, shorter than the {} bytes the checkpoint records", what, p.string(),
                              fs::file_size(p, ec), *resume_bytes));
    }
    if (io::read_file_start(from.string(), what, head.size(), regular) != head)
      throw Error(fmt::format("{} '{}': does not start with the expected header", what, from.string()));
    fs::resize_file(from, *resume_bytes, ec);
    if (ec) throw Error(fmt::format("cannot resume: cannot shorten '{}': {}", from.string(), ec.message()));
    if (from == path_) {
      fs::rename(path_, partial_, ec);
      if (ec) throw Error(fmt::format("cannot resume: cannot rename '{}': {}", path_.string(), ec.message()));
    } else {
      fs::remove(path_, ec);  // a stale finished file from before the crash
    }
    open("ab");
    bytes_ = *resume_bytes;
    rows_ = resume_rows;
  }
  SeriesCsv(const SeriesCsv&) = delete;
  SeriesCsv& operator=(const SeriesCsv&) = delete;
  ~SeriesCsv() {
    if (f_) std::fclose(f_);
  }

  void row(const std::vector<Cell>& cells) {
    line_.clear();
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (c) line_ += ',';
      const auto& v = cells[c].value;
      if (const double* d = std::get_if<double>(&v)) {
        if (!std::isfinite(*d))
          throw Error(fmt::format("'{}': column '{}' of row {} is {}, not a finite number", path_.string(),
                                  header_[c], rows_ + 1, *d));
        line_ += io::format_double(*d);
      } else if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) {
        line_ += fmt::format("{}", *i);
      } else {
        const std::string& s = std::get<std::string>(v);
        if (s.find_first_of(",\"\r\n") == std::string::npos) {
          line_ += s;
        } else {  // RFC 4180
          line_ += '"';
          for (char ch : s) line_ += ch == '"' ? std::string("\"\"") : std::string(1, ch);
          line_ += '"';
        }
      }
    }
    line_ += '\n';
    write(line_);
    ++rows_;
    const auto now = std::chrono::steady_clock::now();
    if (++since_flush_ >= 1000 || std::chrono::duration<double>(now - last_flush_).count() > 2.0) flush();
  }
  void flush() {
    if (!f_) return;
    if (std::fflush(f_) != 0) fail("cannot write");
    since_flush_ = 0;
    last_flush_ = std::chrono::steady_clock::now();
  }
  void finish() {
    if (!f_) return;
    flush();
    ::fsync(fileno(f_));
    if (std::fclose(f_) != 0) {
      f_ = nullptr;
      fail("cannot close");
    }
    f_ = nullptr;
    std::error_code ec;
    fs::rename(partial_, path_, ec);
    if (ec) throw Error(fmt::format("'{}': cannot rename the finished file: {}", path_.string(), ec.message()));
  }
  std::uint64_t bytes() const { return bytes_; }
  std::uint64_t rows() const { return rows_; }

 private:
  void open(const char* mode) {
    io::create_parent_directories(path_);
    f_ = std::fopen(partial_.c_str(), mode);
    if (!f_) fail("cannot open");
    last_flush_ = std::chrono::steady_clock::now();
  }
  void write(const std::string& s) {
    if (std::fwrite(s.data(), 1, s.size(), f_) != s.size()) fail("cannot write");
    bytes_ += s.size();
  }
  [[noreturn]] void fail(const char* what) const {
    throw Error(fmt::format("'{}': {}: {}", path_.string(), what, std::strerror(errno)));
  }
  fs::path path_, partial_;
  std::vector<std::string> header_;
  std::FILE* f_ = nullptr;
  std::string line_;
  std::uint64_t bytes_ = 0, rows_ = 0;
  int since_flush_ = 0;
  std::chrono::steady_clock::time_point last_flush_;
};

const std::vector<std::string> kTrajectoryHeader{"time", "id", "x", "y", "z", "vx", "vy", "vz",
                                                 "qw", "qx", "qy", "qz", "wx", "wy", "wz"};
const std::vector<std::string> kContactHeader{"time", "kind", "id_a", "id_b_or_wall", "sphere_a", "sphere_b_or_feature",
                                              "overlap", "fx", "fy", "fz", "px", "py", "pz"};
const std::vector<std::string> kSinkHeader{"time", "sink", "id", "x", "y", "z", "vx", "vy", "vz", "mass"};
// walls.csv: the force and torque the particles exert on each wall group (the torque about the
// group's own origin, world axes) and where that origin is.
const std::vector<std::string> kWallsHeader{"time", "wall", "fx", "fy", "fz", "tx", "ty", "tz", "x", "y", "z"};

// regions.csv: time, particles present, the count in each region, the particles each sink
// has removed so far.
std::vector<std::string> region_header(const Scenario& sc) {
  std::vector<std::string> h{"time", "particles"};
  for (const auto& r : sc.regions) h.push_back(r.name);
  for (const auto& s : sc.sinks) h.push_back(s.name);
  return h;
}

// ---------------------------------------------------------------------------------------
// Signals: the handler only sets a flag; the run loop checkpoints at the end of the step.
volatile std::sig_atomic_t g_stop_signal = 0;
int g_stop_scopes = 0;  // StopSignals alive; the outermost installs and restores the handlers
struct sigaction g_old_int {}, g_old_term {};

extern "C" void soydem_on_stop_signal(int sig) { g_stop_signal = sig; }

// Progress lines and warnings on standard error: a failed write (a full disk, /dev/full, a
// closed pipe) must not end a run and lose its results, so nothing here throws (fmt::print
// does on a failed write); what the stream does not take is dropped.
void print_to_stderr(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), stderr) != text.size() || std::fflush(stderr) != 0) std::clearerr(stderr);
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) return fmt::format("{:.0f} s", s);
  if (s < 3600) return fmt::format("{:.0f} min {:02.0f} s", std::floor(s / 60), std::fmod(s, 60));
  return fmt::format("{:.0f} h {:02.0f} min", std::floor(s / 3600), std::fmod(s / 60, 60));
}

}  // namespace

StopSignals::StopSignals(bool active) : active_(active) {
  if (!active_ || g_stop_scopes++ > 0) return;  // an outer one has them (a sweep around its runs)
  g_stop_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = soydem_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second Ctrl-C ends the program at once
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

StopSignals::~StopSignals() {
  if (!active_ || --g_stop_scopes > 0) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int stop_signal() { return g_stop_scopes > 0 ? static_cast<int>(g_stop_signal) : 0; }

std::string stop_signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT (Ctrl-C)";
  if (signal == SIGTERM) return "SIGTERM";
  return fmt::format("signal {}", signal);
}

std::string resolved_config_text(const Scenario& sc) { return resolved_yaml(sc.resolved); }

std::uint64_t config_hash(const std::string& text) { return fnv1a(text); }

std::uint64_t content_hash(std::string_view bytes) { return fnv1a(bytes); }

void return_freed_memory_promptly() {
  // Setting the trim threshold also fixes the mmap threshold at its default (mallopt(3)).
  mallopt(M_TRIM_THRESHOLD, 128 * 1024);
}

std::string tunables_with_huge_pages(const std::string& current) {
  const std::string tunable = "glibc.malloc.hugetlb";
  if (current.find(tunable) != std::string::npos) return "";  // the user's choice, or ours
  return (current.empty() ? "" : current + ":") + tunable + "=1";
}

void use_huge_pages_for_large_arrays(char** argv, char** envp) {
#if defined(__linux__) && defined(__GLIBC__)
  // From envp, not getenv/setenv: in .preinit_array the C library's own environment pointer is
  // not set yet (getenv sees nothing, and a setenv there made a new environment of one variable).
  if (argv == nullptr || envp == nullptr) return;
  constexpr std::string_view kTunables = "GLIBC_TUNABLES=";
  auto is_tunables = [&](const char* e) { return std::strncmp(e, kTunables.data(), kTunables.size()) == 0; };
  const char* tunables = nullptr;
  std::size_t n_env = 0;
  for (; envp[n_env] != nullptr; ++n_env) {
    const char* e = envp[n_env];
    if (std::strcmp(e, "SOYDEM_HUGE_PAGES=0") == 0) return;
    if (is_tunables(e)) tunables = e + kTunables.size();
  }
  const std::string next = tunables_with_huge_pages(tunables ? tunables : "");
  if (next.empty()) return;
  {
    // Plain reads: the C++ streams are not set up yet either.
    char mode[128] = {};
    const int fd = open("/sys/kernel/mm/transparent_hugepage/enabled", O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    const ssize_t got = read(fd, mode, sizeof mode - 1);
    close(fd);
    if (got <= 0 || std::strstr(mode, "[never]") != nullptr) return;
  }
  // The same environment with GLIBC_TUNABLES replaced (or added).
  const std::string entry = std::string(kTunables) + next;
  std::vector<char*> env;
  env.reserve(n_env + 2);
  for (std::size_t k = 0; k < n_env; ++k)
    if (!is_tunables(envp[k])) env.push_back(envp[k]);
  env.push_back(const_cast<char*>(entry.c_str()));
  env.push_back(nullptr);
  execve("/proc/self/exe", argv, env.data());  // returns only on failure: go on as it is
#else
  (void)argv;
  (void)envp;
#endif
}

CheckpointFile read_checkpoint(const std::string& path_in) {
  std::error_code ec;
  fs::path path(path_in);
  if (fs::is_directory(path, ec)) path /= "checkpoint.bin";
  const std::string name = path.string();
  // Read as the scenario's own files are (io::read_whole_file): a missing or unreadable file, a
  // directory or a device (which a stream would read for ever) is named with the reason.
  std::string data;
  try {
    data = io::read_whole_file(name, "checkpoint");
  } catch (const Error& e) {
    if (path.string() == path_in || fs::exists(path, ec)) throw;
    throw Error(fmt::format("{} (no checkpoint was written in '{}'?)", e.what(), path_in));
  }
  const std::size_t head = 8 + 4 + 8 + 8;
  if (data.size() < head + 8 || std::memcmp(data.data(), kCheckpointMagic, 8) != 0)
    throw Error(fmt::format("checkpoint '{}': not a soydem checkpoint (wrong magic or too short)", name));
  Reader r{data, fmt::format("checkpoint '{}'", name), 8};
  const auto version = r.get<std::uint32_t>();
  const auto hash = r.get<std::uint64_t>();
  const auto payload = r.get<std::uint64_t>();
  if (payload != data.size() - head - 8)
    throw Error(fmt::format("checkpoint '{}': truncated or damaged: {} bytes, the header says {}", name, data.size(),
                            payload + head + 8));
  std::uint64_t stored_sum = 0;
  std::memcpy(&stored_sum, data.data() + data.size() - 8, 8);
  if (fnv1a(std::string_view(data).substr(0, data.size() - 8)) != stored_sum)
    throw Error(fmt::format("checkpoint '{}': corrupt (checksum mismatch); it cannot be used", name));
  if (version < kOldestCheckpointVersion || version > kCheckpointVersion)
    throw Error(fmt::format("checkpoint '{}': format version {}, this soydem reads versions {} to {}", name, version,
                            kOldestCheckpointVersion, kCheckpointVersion));
  CheckpointFile f;
  f.path = name;
  f.config_hash = hash;
  r.b = std::string_view(data).substr(0, data.size() - 8);
  f.source = r.get_str();
  f.config_text = r.get_str();
  f.sim_state = r.get_str();
  f.runner_state = r.get_str();
  if (version >= 2) {
    const std::string list = r.get_str();
    Reader files{list, fmt::format("checkpoint '{}' (input files)", name)};
    const auto n = files.get<std::uint64_t>();
    for (std::uint64_t i = 0; i < n; ++i) {
      InputFile in;
      in.key = files.get_str();
      in.path = files.get_str();
      in.hash = files.get<std::uint64_t>();
      f.input_files.push_back(std::move(in));
    }
    if (files.pos != files.b.size()) throw Error(files.what + ": extra bytes");
  }
  if (r.pos != r.b.size()) throw Error(fmt::format("checkpoint '{}': corrupt (extra bytes)", name));
  if (config_hash(f.config_text) != hash)
    throw Error(fmt::format("checkpoint '{}': corrupt (the stored config does not match its hash)", name));
  return f;
}

struct Runner::Impl {
  std::unique_ptr<SeriesCsv> trajectories, contacts, regions, sinks, walls;
  std::vector<std::uint64_t> sink_counts;  // per sink, removed so far
  std::vector<double> sink_mass;           // per sink, the mass removed so far (kg)
  double next_region = 0;                  // next regions.csv row (interval schedule)
  std::size_t next_region_time = 0;        // or the index into outputs.region_times
  double last_region_row = -1;             // time of the last row written
  std::vector<std::uint64_t> factory_inserted;  // per timed factory
  std::vector<std::mt19937_64> factory_rng;
  std::unique_ptr<io::PvdCollection> pvd;
  // The last walls frame written and the wall poses it shows: a frame whose walls have not
  // moved since lists that file again instead of writing the same surfaces anew (a perforated
  // deck is megabytes a frame).
  std::string walls_frame;
  std::vector<Pose> walls_frame_poses;
  double next_traj = 0, next_contact = 0, next_vtk = 0, next_checkpoint = 0, next_walls = 0;
  std::size_t next_snapshot = 0;
  double checkpoint_every = 0;
  bool allow_overlap = false;
  io::ViewSpec view = io::ViewSpec::front();
  std::string color_by = "velocity";
  std::string config_text;  // resolved config (YAML), stored in checkpoints
  std::string input_files;  // the scenario's input files with their hashes, as checkpoints store them
  // Set by resume(): CSV positions to continue from.
  bool resumed = false;
  std::optional<std::uint64_t> traj_bytes, contact_bytes, region_bytes, sink_bytes, walls_bytes;
  std::uint64_t traj_rows = 0, contact_rows = 0, region_rows = 0, sink_rows = 0, walls_rows = 0;
  // The state at the last passed blow-up check; last_good_state.ckpt is assembled from it
  // (config, checksum) only on a blow-up. The buffers are reused from check to check: a
  // fresh copy every 100 steps cost about a quarter of a dense run (allocation, page
  // faults, the checksum).
  std::string last_good_sim, last_good_runner;
  std::int64_t last_good_step = -1;  // -1: nothing kept
  double last_good_time = 0;
  std::int64_t blowup_step = -1;  // set by stop_on_blowup: where the run blew up
  double blowup_time = 0;
  std::ostringstream rng_text;  // reused by runner_state()
  // Warnings of this session (also printed as they come): summary.json "warnings".
  std::vector<std::string> warnings;
};

Runner::Runner(Scenario& scenario, RunOptions options)
    : sc_(scenario), opt_(std::move(options)), impl_(std::make_shared<Impl>()) {
  out_dir_ = opt_.out_dir.empty() ? sc_.outputs.directory : opt_.out_dir;
  std::error_code ec;
  fs::create_directories(out_dir_, ec);
  if (ec) throw Error(fmt::format("cannot create the output folder '{}': {}", out_dir_, ec.message()));
  impl_->config_text = resolved_config_text(sc_);
  impl_->input_files = input_files_bytes(sc_.input_files);

  // Options that the command line sets, else the config (its defaults filled in by the loader).
  impl_->checkpoint_every = opt_.checkpoint_every > 0 ? opt_.checkpoint_every : sc_.outputs.checkpoint_interval;
  impl_->allow_overlap = opt_.allow_initial_overlap ? *opt_.allow_initial_overlap : sc_.allow_initial_overlap;
  impl_->sink_counts.assign(sc_.sinks.size(), 0);
  impl_->sink_mass.assign(sc_.sinks.size(), 0.0);
  impl_->factory_inserted.assign(sc_.timed_factories.size(), 0);
  for (const auto& f : sc_.timed_factories) impl_->factory_rng.emplace_back(f.seed ^ 0xfac7041eULL);
  const std::string view = opt_.snapshot_view.empty() ? sc_.outputs.snapshot_view : opt_.snapshot_view;
  if (view == "front") impl_->view = io::ViewSpec::front();
  else if (view == "side") impl_->view = io::ViewSpec::side();
  else if (view == "top") impl_->view = io::ViewSpec::top();
  else throw Error(fmt::format("snapshot view '{}': expected front, side or top (outputs.snapshot_view / --view)", view));
  // outputs.snapshot_frame: the particles, the walls (planes are infinite and frame nothing) or both.
  impl_->view.fit_particles = sc_.outputs.snapshot_frame != "walls";
  impl_->view.fit_walls = sc_.outputs.snapshot_frame != "particles";
  impl_->color_by = opt_.color_by.empty() ? sc_.outputs.color_by : opt_.color_by;
  if (impl_->color_by != "velocity" && impl_->color_by != "body" && impl_->color_by != "material")
    throw Error(fmt::format("snapshot colouring '{}': expected velocity, body or material (outputs.color_by / --color-by)",
                            impl_->color_by));
}

std::string Runner::checkpoint_path() const { return (fs::path(out_dir_) / "checkpoint.bin").string(); }

const std::vector<std::uint64_t>& Runner::sink_counts() const { return impl_->sink_counts; }

// ---------------------------------------------------------------------------------------
// Blow-up checks.

namespace {

// What an overlap is measured against: a sphere's radius, or an ellipsoid's smallest
// semi-axis (its entry in the sphere arrays is the bounding sphere, radius the largest one,
// which would let a seed sink about 1.4 times deeper before the check saw it).
double overlap_scale(const Simulation& sim, int sphere) {
  const BodyTemplate& t = sim.templates()[sim.bodies().template_index[sim.spheres().body[sphere]]];
  return t.kind == ShapeKind::Ellipsoid ? t.semi_axes.minCoeff() : sim.spheres().radius[sphere];
}

double overlap_scale(const Simulation& sim, const ParticleContact& c) {
  return std::min(overlap_scale(sim, c.sphere_a), overlap_scale(sim, c.sphere_b));
}

}  // namespace

std::string Runner::find_blowup(bool check_overlaps) const {
  const Simulation& sim = *sc_.sim;
  const BodyArrays& b = sim.bodies();
  auto cause = [&](const std::string& extra) {
    // A gravity of more than 100 g is named first: no time step makes that a grain's run.
    const double g = sim.settings().gravity.norm();
    const std::string gravity =
        g > 1e3 ? fmt::format("simulation.gravity ({:.3g} m/s^2, {:.3g} times Earth's) is probably a slip: check it. ", g,
                              g / 9.81)
                : std::string();
    return fmt::format(
        "Probable cause: {}the time step ({:.3g} s, {}) is too large for the stiffest contact, or the "
        "stiffness/overlap is unphysical{}. Try a smaller time_step or time_step_safety, or check the "
        "materials' Young's modulus and the initial positions.",
        gravity, sim.dt(), sim.time_step_info().method, extra);
  };
  // "the simulation blew up at step 300 (t = 0.0066 s): body 5 at (x, y, z) m"
  auto at = [&](int slot, const char* body) {
    const Vec3& x = b.position[slot];
    return fmt::format("the simulation blew up at step {} (t = {:.6g} s): {} {} at ({:.4g}, {:.4g}, {:.4g}) m",
                       sim.step_count(), sim.time(), body, b.id[slot], x.x(), x.y(), x.z());
  };
  for (std::size_t i = 0; i < b.size(); ++i) {
    const bool finite = b.position[i].allFinite() && b.velocity[i].allFinite() &&
                        b.angular_momentum_body[i].allFinite() && b.orientation[i].coeffs().allFinite();
    const double speed = finite ? b.velocity[i].norm() : 0.0;
    if (finite && speed <= opt_.max_speed) continue;
    return fmt::format("{} has {}. {}", at(i, "body"),
                       finite ? fmt::format("speed {:.3g} m/s (limit {:.3g} m/s)", speed, opt_.max_speed)
                              : std::string("a non-finite (NaN) position, orientation or velocity"),
                       cause(""));
  }
  if (!check_overlaps) return {};
  auto too_deep = [&](double overlap, double r, const char* whose) {
    return fmt::format("{:.3g} mm, {:.0f} % of {} radius (sphere radius, or an ellipsoid's smallest semi-axis; limit "
                       "{:.0f} %), far beyond the contact law's range",
                       1e3 * overlap, 100 * overlap / r, whose, 100 * opt_.max_overlap_fraction);
  };
  for (const auto& c : sim.particle_contacts()) {
    const double r = overlap_scale(sim, c);
    if (c.overlap <= opt_.max_overlap_fraction * r) continue;
    return fmt::format("{} and {} overlap by {}. {}", at(c.body_a, "bodies"), b.id[c.body_b],
                       too_deep(c.overlap, r, "the smaller"), cause(""));
  }
  for (const auto& c : sim.wall_contacts()) {
    const double r = overlap_scale(sim, c.sphere);
    if (c.overlap <= opt_.max_overlap_fraction * r) continue;
    return fmt::format("{} overlaps wall group '{}' by {}. {}", at(c.body, "body"), sim.wall_groups()[c.group].name,
                       too_deep(c.overlap, r, "its"),
                       cause(" (a wall moving too fast, or too soft a contact)"));
  }
  return {};
}

void Runner::check_state() const {
  const std::string m = find_blowup(true);
  if (!m.empty()) throw BlowUpError(m);
}

namespace {

bool is_ellipsoid_body(const Simulation& sim, int slot) {
  return sim.templates()[sim.bodies().template_index[slot]].kind == ShapeKind::Ellipsoid;
}

// Decided from the templates, not from the bodies present, so that every frame of a series
// has the same parts even while factories insert or sinks remove bodies.
bool has_ellipsoid_templates(const Simulation& sim) {
  return std::any_of(sim.templates().begin(), sim.templates().end(),
                     [](const BodyTemplate& t) { return t.kind == ShapeKind::Ellipsoid; });
}

// The sub-spheres of sphere/clump bodies. An ellipsoid body's single SphereArrays entry is
// only its bounding sphere for the neighbour search: it goes to the ellipsoid file instead.
void write_particles_vtu(const Simulation& sim, const std::string& path) {
  const SphereArrays& s = sim.spheres();
  const BodyArrays& b = sim.bodies();
  std::vector<Vec3> pos, vel, omega;
  std::vector<double> radius;
  std::vector<std::int64_t> body_id;
  std::vector<int> material;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const int i = s.body[k];
    if (is_ellipsoid_body(sim, i)) continue;
    pos.push_back(s.position[k]);
    radius.push_back(s.radius[k]);
    body_id.push_back(b.id[i]);
    material.push_back(sim.templates()[b.template_index[i]].material);
    vel.push_back(sim.point_velocity(i, s.position[k]));
    omega.push_back(sim.angular_velocity(i));
  }
  io::VtkOptions vo;
  vo.time = sim.time();
  io::write_spheres_vtu(path, pos, radius,
                        {io::DataArray::integers("body_id", body_id), io::DataArray::integers("material", material),
                         io::DataArray::vectors("velocity", vel), io::DataArray::vectors("angular_velocity", omega)},
                        vo);
}

// The contact network (force chains): each touching contact a line, between the two sub-spheres'
// centres, or from the sub-sphere's centre to the contact point on a wall, with the force on the
// particle (the first body), its normal part (positive when pressing) and the overlap.
void write_contacts_vtu(const Simulation& sim, const std::string& path) {
  const SphereArrays& s = sim.spheres();
  std::vector<Vec3> points;
  std::vector<std::array<int, 2>> segments;
  std::vector<Vec3> force;
  std::vector<double> normal_force, overlap;
  std::vector<int> kind;
  auto add = [&](const Vec3& from, const Vec3& to, const Vec3& f, double delta, int k) {
    const int i = static_cast<int>(points.size());
    points.push_back(from);
    points.push_back(to);
    segments.push_back({i, i + 1});
    const Vec3 d = to - from;
    const double len = d.norm();
    force.push_back(f);
    normal_force.push_back(len > 0 ? -f.dot(d) / len : 0.0);
    overlap.push_back(delta);
    kind.push_back(k);
  };
  for (const auto& c : sim.particle_contacts())
    add(s.position[c.sphere_a], s.position[c.sphere_b], c.force, c.overlap, 0);
  for (const auto& c : sim.wall_contacts())
    if (c.overlap > 0) add(s.position[c.sphere], c.point, c.force, c.overlap, 1);
  io::VtkOptions vo;
  vo.time = sim.time();
  io::write_lines_vtu(path, points, segments,
                      {io::DataArray::vectors("force", force), io::DataArray::scalars("normal_force", normal_force),
                       io::DataArray::scalars("overlap", overlap), io::DataArray::integers("kind", kind)},
                      vo);
}

// Ellipsoid bodies, one point each, glyph-ready (the `shape` tensor for ParaView's Tensor
// Glyph, see docs/output.md), with `orientation` as the quaternion (w, x, y, z).
void write_ellipsoid_bodies_vtu(const Simulation& sim, const std::string& path) {
  const BodyArrays& b = sim.bodies();
  std::vector<Vec3> pos, axes, vel, omega;
  std::vector<Quat> rot;
  std::vector<double> quat;
  std::vector<std::int64_t> body_id;
  std::vector<int> material;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!is_ellipsoid_body(sim, static_cast<int>(i))) continue;
    const BodyTemplate& t = sim.templates()[b.template_index[i]];
    const Quat q = b.orientation[i].normalized();
    pos.push_back(b.position[i]);
    rot.push_back(q);
    axes.push_back(t.semi_axes);
    quat.insert(quat.end(), {q.w(), q.x(), q.y(), q.z()});
    body_id.push_back(b.id[i]);
    material.push_back(t.material);
    vel.push_back(b.velocity[i]);
    omega.push_back(sim.angular_velocity(i));
  }
  io::DataArray orientation{"orientation", 4, std::move(quat)};
  io::VtkOptions vo;
  vo.time = sim.time();
  io::write_ellipsoids_vtu(path, pos, rot, axes,
                           {io::DataArray::integers("body_id", body_id), io::DataArray::integers("material", material),
                            io::DataArray::vectors("velocity", vel), io::DataArray::vectors("angular_velocity", omega),
                            std::move(orientation)},
                           vo);
}

}  // namespace

void Runner::stop_on_blowup(const std::string& message) {
  Simulation& sim = *sc_.sim;
  const fs::path dir(out_dir_);
  std::string kept;
  // Rows written so far passed the check before being written: keep them.
  if (impl_->trajectories) impl_->trajectories->finish();
  if (impl_->contacts) impl_->contacts->finish();
  if (impl_->regions) impl_->regions->finish();
  if (impl_->sinks) impl_->sinks->finish();
  if (impl_->walls) impl_->walls->finish();
  impl_->blowup_step = sim.step_count();  // before the state is set back to the last good one
  impl_->blowup_time = sim.time();
  if (impl_->last_good_step >= 0) {
    const fs::path ck = dir / "last_good_state.ckpt";
    const fs::path vtu = dir / "last_good_state.vtu";
    io::write_file_atomically(ck, checkpoint_bytes(impl_->last_good_sim, impl_->last_good_runner));
    const CheckpointFile f = read_checkpoint(ck.string());
    sim.restore_state(f.sim_state);
    write_particles_vtu(sim, vtu.string());
    std::string files = fmt::format("'{}'", vtu.string());
    if (has_ellipsoid_templates(sim)) {
      const fs::path evtu = dir / "last_good_state_ellipsoids.vtu";
      write_ellipsoid_bodies_vtu(sim, evtu.string());
      files += fmt::format(", '{}'", evtu.string());
    }
    kept = fmt::format(" The last good state (step {}, t = {:.6g} s) is kept in {} and '{}'.", impl_->last_good_step,
                       impl_->last_good_time, files, ck.string());
  }
  throw BlowUpError(message + kept);
}

namespace {
// How a body is named in the config: a listed particle by its key, any other by its id. Every
// start check names particles this way (overlapping each other, inside or behind a wall,
// coincident, too fast).
// A factory's particle at the start by its factory: the bodies are made in that order (the
// listed particles, then each factory without a rate, its `count` of them); a rate factory's
// particles are made during the run and keep their ids only.
std::string body_name(const Scenario& sc, std::int64_t id) {
  const auto it = sc.resolved.find("particles");
  std::int64_t first = 0;
  if (it != sc.resolved.end() && it->is_array()) {
    if (id >= 0 && id < static_cast<std::int64_t>(it->size())) return fmt::format("'particles.{}' (body {})", id, id);
    first = static_cast<std::int64_t>(it->size());
  }
  const auto f = sc.resolved.find("factories");
  if (id >= first && f != sc.resolved.end() && f->is_array())
    for (std::size_t k = 0; k < f->size(); ++k) {
      const auto& fac = (*f)[k];
      if (!fac.is_object() || !fac.contains("count") || !fac["count"].is_number()) break;
      if (fac.contains("rate") && fac["rate"].is_number() && fac["rate"].get<double>() > 0) continue;
      const auto count = fac["count"].get<std::int64_t>();
      if (id < first + count)
        return fmt::format("particle {} of factory '{}' ('factories.{}') (body {})", id - first,
                           fac.value("name", std::string("?")), k, id);
      first += count;
    }
  return fmt::format("body {}", id);
}

// How a wall group is named in the config: its name and, when it is one, its key 'walls.N'.
std::string wall_name(const Scenario& sc, int group) {
  const std::string& name = sc.sim->wall_groups()[group].name;
  const auto it = sc.resolved.find("walls");
  if (it != sc.resolved.end() && it->is_array())
    for (std::size_t k = 0; k < it->size(); ++k) {
      const auto& w = (*it)[k];
      if (w.is_object() && w.contains("name") && w["name"].is_string() && w["name"].get<std::string>() == name)
        return fmt::format("wall '{}' ('walls.{}')", name, k);
    }
  return fmt::format("wall '{}'", name);
}
}  // namespace

// Two bodies whose centres, or two of whose spheres' centres, are the same point: the contact
// code has no direction at distance 0 and skips the pair, so they pass through each other
// (docs/running.md). Refused even with allow_initial_overlap: no setting makes that a run.
void Runner::check_coincident_centres() const {
  const Simulation& sim = *sc_.sim;
  const BodyArrays& b = sim.bodies();
  const SphereArrays& s = sim.spheres();
  struct Key {
    std::uint64_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      return static_cast<std::size_t>((k.x * 0x9E3779B97F4A7C15ull) ^ (k.y * 0xC2B2AE3D27D4EB4Full) ^
                                      (k.z * 0x165667B19E3779F9ull));
    }
  };
  auto key_of = [](const Vec3& p) {
    auto bits = [](double v) {
      if (v == 0) v = 0;  // -0 and +0 are the same point
      std::uint64_t u;
      std::memcpy(&u, &v, sizeof u);
      return u;
    };
    return Key{bits(p.x()), bits(p.y()), bits(p.z())};
  };
  std::unordered_map<Key, int, Hash> first;  // point -> body slot
  std::size_t pairs = 0;
  int wa = -1, wb = -1;
  Vec3 where = Vec3::Zero();
  auto visit = [&](const Vec3& p, int body) {
    auto [it, fresh] = first.emplace(key_of(p), body);
    if (fresh || it->second == body) return;
    if (pairs++ == 0) {
      wa = it->second;
      wb = body;
      where = p;
    }
  };
  first.reserve(b.size() + s.size());
  for (std::size_t i = 0; i < b.size(); ++i) visit(b.position[i], static_cast<int>(i));
  first.clear();
  for (std::size_t i = 0; i < b.size() && pairs == 0; ++i)
    for (int k = b.first_sphere[i]; k < b.first_sphere[i + 1]; ++k)
      visit(b.position[i] + b.orientation[i] * s.offset[k], static_cast<int>(i));
  if (pairs == 0) return;
  throw Error(fmt::format(
      "{}: {} and {} start with their centres (or the centres of two of their spheres) at the same point "
      "({:.4g}, {:.4g}, {:.4g}) m{}. At distance 0 a contact has no direction: they would pass through each "
      "other. Move them apart (allow_initial_overlap does not allow coincident particles)",
      sc_.source, body_name(sc_, b.id[wa]), body_name(sc_, b.id[wb]), where.x(), where.y(), where.z(),
      pairs > 1 ? fmt::format(" ({} particles in all start where another one is)", pairs) : std::string()));
}

void Runner::check_initial_overlaps() const {
  check_coincident_centres();
  check_initial_speeds();
  const Simulation& sim = *sc_.sim;
  const BodyArrays& b = sim.bodies();
  // Refused, or with allow_initial_overlap a warning (the run then goes on).
  auto report = [&](const std::string& what, const char* fix) {
    if (!impl_->allow_overlap)
      throw Error(what + ". " + fix + ", or set simulation.allow_initial_overlap: true (soydem run --allow-overlap) "
                                      "to run anyway");
    warn(fmt::format("{} (allowed by allow_initial_overlap)", what));
  };
  {
    // Counted per pair of particles, not per pair of sub-spheres (two clumps may touch with
    // several): each pair's contacts are contiguous in the list (key order: body a, body b).
    std::size_t count = 0;
    double worst = 0;
    const ParticleContact* worst_c = nullptr;
    std::pair<int, int> last_pair{-1, -1};
    for (const auto& c : sim.particle_contacts()) {
      const double f = c.overlap / overlap_scale(sim, c);
      if (f <= opt_.max_initial_overlap) continue;
      if (std::pair{c.body_a, c.body_b} != last_pair) ++count;
      last_pair = {c.body_a, c.body_b};
      if (f > worst) {
        worst = f;
        worst_c = &c;
      }
    }
    if (count > 0) {
      const Vec3& xa = b.position[worst_c->body_a];
      const Vec3& xb = b.position[worst_c->body_b];
      report(fmt::format(
          "{}: {} pair(s) of particles overlap at the start by more than {:.0f} % of the smaller radius (sphere "
          "radius, or an ellipsoid's smallest semi-axis); the worst: "
          "{} at ({:.4g}, {:.4g}, {:.4g}) m and {} at ({:.4g}, {:.4g}, {:.4g}) m overlap by {:.0f} %. They would "
          "fly apart (the run would blow up)",
          sc_.source, count, 100 * opt_.max_initial_overlap, body_name(sc_, b.id[worst_c->body_a]), xa.x(), xa.y(),
          xa.z(), body_name(sc_, b.id[worst_c->body_b]), xb.x(), xb.y(), xb.z(), 100 * worst),
          "Move them apart");
    }
  }
  // Particles sunk into a wall (plane, box, mesh...) beyond the same tolerance: the wall would
  // throw them out at high speed. A seed resting on a deck overlaps it by far less.
  {
    std::vector<char> seen(b.size(), 0);
    std::size_t count = 0;
    double worst = 0;
    const WallContactState* worst_c = nullptr;
    for (const auto& c : sim.wall_contacts()) {
      const double f = c.overlap / overlap_scale(sim, c.sphere);
      if (f <= opt_.max_initial_overlap) continue;
      if (!seen[c.body]) ++count;
      seen[c.body] = 1;
      if (f > worst) {
        worst = f;
        worst_c = &c;
      }
    }
    if (count > 0) {
      const Vec3& x = b.position[worst_c->body];
      report(fmt::format(
          "{}: {} particle(s) start inside a wall, overlapping it by more than {:.0f} % of the radius (sphere radius, "
          "or an ellipsoid's smallest semi-axis); the worst: {} at ({:.4g}, {:.4g}, {:.4g}) m is {:.3g} mm ({:.0f} %) "
          "inside {}. The wall would throw it out (the run would blow up)",
          sc_.source, count, 100 * opt_.max_initial_overlap, body_name(sc_, b.id[worst_c->body]), x.x(), x.y(), x.z(),
          1e3 * worst_c->overlap, 100 * worst, wall_name(sc_, worst_c->group)),
          "Move them out of the wall");
    }
  }
  // Particles wholly behind a plane wall: a plane pushes only what is on its normal's side, so
  // they would pass through it (a floor: fall for ever).
  {
    std::size_t count = 0;
    std::int64_t first_id = -1;
    int first_group = -1;
    double first_depth = 0;
    Vec3 first_x = Vec3::Zero();
    std::vector<char> seen(b.size(), 0);
    const auto& groups = sim.wall_groups();
    for (std::size_t g = 0; g < groups.size(); ++g)
      for (const auto& shape : groups[g].shapes) {
        const auto* plane = dynamic_cast<const PlaneShape*>(shape.get());
        if (!plane) continue;
        const Vec3 point = groups[g].pose.to_world(plane->point());
        const Vec3 normal = groups[g].pose.rotation * plane->normal();
        for (std::size_t i = 0; i < b.size(); ++i) {
          const double r = sim.templates()[b.template_index[i]].bounding_radius;
          const double d = (b.position[i] - point).dot(normal);
          if (!(d < -r) || seen[i]) continue;
          seen[i] = 1;
          if (count++ == 0) {
            first_id = b.id[i];
            first_group = static_cast<int>(g);
            first_depth = -d;
            first_x = b.position[i];
          }
        }
      }
    if (count > 0)
      report(fmt::format(
          "{}: {} particle(s) start wholly behind a plane wall (on the side its normal points away from), where the "
          "plane never touches them: they would pass through it. The first: {} at ({:.4g}, {:.4g}, {:.4g}) m, its "
          "centre {:.3g} mm behind {}",
          sc_.source, count, body_name(sc_, first_id), first_x.x(), first_x.y(), first_x.z(), 1e3 * first_depth,
          wall_name(sc_, first_group)),
          "Move them to the side its normal points to, or turn the normal round");
  }
}

// A body faster than the runaway limit at the start is the config's doing (a velocity in mm/s
// written as m/s, a typo), not a blow-up: refused before the first step.
void Runner::check_initial_speeds() const {
  const Simulation& sim = *sc_.sim;
  const BodyArrays& b = sim.bodies();
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double speed = b.velocity[i].norm();
    if (!(speed > opt_.max_speed) || !std::isfinite(speed)) continue;
    throw Error(fmt::format(
        "{}: {} starts with a speed of {:.4g} m/s, more than the {:.4g} m/s at which the run would call it a "
        "blow-up (docs/running.md). Velocities are in m/s: give it a smaller one",
        sc_.source, body_name(sc_, b.id[i]), speed, opt_.max_speed));
  }
}

void Runner::warn(const std::string& message) const {
  impl_->warnings.push_back(message);
  print_to_stderr(fmt::format("warning: {}\n", message));
}

// ---------------------------------------------------------------------------------------
// Outputs.

void Runner::write_vtk_frame() {
  const Simulation& sim = *sc_.sim;
  if (!impl_->pvd) impl_->pvd = std::make_unique<io::PvdCollection>((fs::path(out_dir_) / "series.pvd").string());
  const std::string name = fmt::format("particles_{:05d}.vtu", vtk_frame_);
  const std::string path = (fs::path(out_dir_) / name).string();
  write_particles_vtu(sim, path);
  io::VtkOptions vo;
  vo.time = sim.time();
  impl_->pvd->add(sim.time(), path, 0, "", "particles");
  if (has_ellipsoid_templates(sim)) {
    // Part 2, so that the parts of sphere-only runs keep their numbers (0 particles, 1 walls).
    const std::string ename = fmt::format("ellipsoids_{:05d}.vtu", vtk_frame_);
    const std::string epath = (fs::path(out_dir_) / ename).string();
    write_ellipsoid_bodies_vtu(sim, epath);
    impl_->pvd->add(sim.time(), epath, 2, "", "ellipsoids");
  }
  if (sc_.outputs.vtk_contacts) {
    const std::string cpath = (fs::path(out_dir_) / fmt::format("contacts_{:05d}.vtu", vtk_frame_)).string();
    write_contacts_vtu(sim, cpath);
    impl_->pvd->add(sim.time(), cpath, 3, "", "contacts");
  }
  const auto same_pose = [](const Pose& a, const Pose& b) {
    return a.translation == b.translation && a.rotation.coeffs() == b.rotation.coeffs();
  };
  const auto& groups = sim.wall_groups();
  const bool walls_unmoved =
      !impl_->walls_frame.empty() && impl_->walls_frame_poses.size() == groups.size() &&
      std::equal(groups.begin(), groups.end(), impl_->walls_frame_poses.begin(),
                 [&](const WallGroup& g, const Pose& p) { return same_pose(g.pose, p); });
  if (walls_unmoved) {
    impl_->pvd->add(sim.time(), impl_->walls_frame, 1, "", "walls");
  } else if (!groups.empty()) {
    std::vector<SurfaceMesh> parts;
    for (const auto& w : sim.wall_groups()) {
      SurfaceMesh m;
      for (const auto& shape : w.shapes) {
        const SurfaceMesh sm = shape->surface(1.0);
        const int base = static_cast<int>(m.vertices.size());
        m.vertices.insert(m.vertices.end(), sm.vertices.begin(), sm.vertices.end());
        for (auto t : sm.triangles) m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
      }
      parts.push_back(io::transform_surface(m, w.pose));
    }
    const io::MergedSurface merged = io::merge_surfaces(parts);
    std::vector<int> group(merged.part.begin(), merged.part.end());
    const std::string wname = fmt::format("walls_{:05d}.vtu", vtk_frame_);
    const std::string wpath = (fs::path(out_dir_) / wname).string();
    io::write_surface_vtu(wpath, merged.mesh, {io::DataArray::integers("wall_group", group)}, {}, vo);
    impl_->pvd->add(sim.time(), wpath, 1, "", "walls");
    impl_->walls_frame = wpath;
    impl_->walls_frame_poses.clear();
    for (const auto& w : groups) impl_->walls_frame_poses.push_back(w.pose);
  }
  ++vtk_frame_;
}

void Runner::write_snapshot(const std::string& png_path) const {
  const Simulation& sim = *sc_.sim;
  const BodyArrays& b = sim.bodies();
  io::Scene scene;
  // The scene's colour arrays list spheres first, then ellipsoids: keep the owning body of each.
  std::vector<int> owner;
  const SphereArrays& s = sim.spheres();
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (is_ellipsoid_body(sim, s.body[k])) continue;
    scene.centers.push_back(s.position[k]);
    scene.radii.push_back(s.radius[k]);
    owner.push_back(s.body[k]);
  }
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!is_ellipsoid_body(sim, static_cast<int>(i))) continue;
    scene.ellipsoid_centers.push_back(b.position[i]);
    scene.ellipsoid_orientations.push_back(b.orientation[i].normalized());
    scene.ellipsoid_semi_axes.push_back(sim.templates()[b.template_index[i]].semi_axes);
    owner.push_back(static_cast<int>(i));
  }
  const std::size_t n_spheres = scene.centers.size();
  if (impl_->color_by == "velocity") {
    scene.scalar.resize(owner.size());
    for (std::size_t k = 0; k < owner.size(); ++k)
      scene.scalar[k] = k < n_spheres ? sim.point_velocity(owner[k], scene.centers[k]).norm()
                                      : b.velocity[owner[k]].norm();
    scene.scalar_label = "|v| [m/s]";
  } else {
    scene.category.resize(owner.size());
    for (std::size_t k = 0; k < owner.size(); ++k)
      scene.category[k] = impl_->color_by == "body" ? static_cast<int>(b.id[owner[k]])
                                                    : sim.templates()[b.template_index[owner[k]]].material;
  }
  for (const auto& w : sim.wall_groups())
    for (const auto& shape : w.shapes) {
      scene.walls.push_back(io::transform_surface(shape->surface(0.3), w.pose));
      const Aabb b = shape->bounds();  // a plane's is huge: its drawn patch frames nothing
      scene.wall_unbounded.push_back(!((b.hi - b.lo).array().abs() < 1e6).all());
    }
  scene.title = fmt::format("t = {:.4f} s", sim.time());
  io::render_scene(scene, impl_->view, png_path);
}

// ---------------------------------------------------------------------------------------
// Checkpoints.

void Runner::runner_state(std::string& out) const {
  Bytes o{std::move(out)};  // its capacity is kept
  o.buf.clear();
  o.put(kRunnerStateVersion);
  o.put(impl_->next_traj);
  o.put(impl_->next_contact);
  o.put(impl_->next_vtk);
  o.put(impl_->next_checkpoint);
  o.put(static_cast<std::uint64_t>(impl_->next_snapshot));
  o.put(static_cast<std::int32_t>(vtk_frame_));
  for (const SeriesCsv* csv : {impl_->trajectories.get(), impl_->contacts.get(), impl_->regions.get(),
                               impl_->sinks.get()}) {
    o.put(static_cast<std::uint8_t>(csv != nullptr));
    o.put(csv ? csv->bytes() : std::uint64_t{0});
    o.put(csv ? csv->rows() : std::uint64_t{0});
  }
  o.put(static_cast<std::uint64_t>(impl_->sink_counts.size()));
  for (std::uint64_t c : impl_->sink_counts) o.put(c);
  o.put(impl_->next_region);
  o.put(static_cast<std::uint64_t>(impl_->next_region_time));
  o.put(impl_->last_region_row);
  o.put(static_cast<std::uint64_t>(impl_->factory_inserted.size()));
  for (std::size_t k = 0; k < impl_->factory_inserted.size(); ++k) {
    o.put(impl_->factory_inserted[k]);
    std::ostringstream& rng = impl_->rng_text;
    rng.str(std::string());
    rng << impl_->factory_rng[k];
    o.put_str(rng.view());
  }
  const auto* entries = impl_->pvd ? &impl_->pvd->entries() : nullptr;
  o.put(static_cast<std::uint64_t>(entries ? entries->size() : 0));
  if (entries)
    for (const auto& e : *entries) {
      o.put(e.time);
      o.put_str(e.file);
      o.put(static_cast<std::int32_t>(e.part));
      o.put_str(e.group);
      o.put_str(e.name);
    }
  o.put(sc_.seed);
  o.put(impl_->next_walls);
  o.put(static_cast<std::uint8_t>(impl_->walls != nullptr));
  o.put(impl_->walls ? impl_->walls->bytes() : std::uint64_t{0});
  o.put(impl_->walls ? impl_->walls->rows() : std::uint64_t{0});
  for (double m : impl_->sink_mass) o.put(m);
  out = std::move(o.buf);
}

std::string Runner::checkpoint_bytes(std::string_view sim_state, std::string_view runner) const {
  std::error_code ec;
  const fs::path src(sc_.source);
  const std::string source =
      fs::is_regular_file(src, ec) ? fs::absolute(src).lexically_normal().string() : sc_.source;
  const std::string& config = impl_->config_text;
  const std::string_view parts[] = {source, config, sim_state, runner, impl_->input_files};
  std::uint64_t payload = 0;
  for (std::string_view p : parts) payload += 8 + p.size();
  Bytes out;
  out.buf.reserve(8 + 4 + 8 + 8 + payload + 8);
  out.buf.append(kCheckpointMagic, 8);
  out.put(kCheckpointVersion);
  out.put(config_hash(config));
  out.put(payload);
  for (std::string_view p : parts) out.put_str(p);
  out.put(fnv1a(out.buf));
  return out.buf;
}

std::string Runner::write_checkpoint(const std::string& path_in) const {
  const std::string path = path_in.empty() ? checkpoint_path() : path_in;
  // The CSV files must hold every row the checkpoint counts.
  if (impl_->trajectories) impl_->trajectories->flush();
  if (impl_->contacts) impl_->contacts->flush();
  if (impl_->walls) impl_->walls->flush();
  std::string runner;
  runner_state(runner);
  io::write_file_atomically(path, checkpoint_bytes(sc_.sim->save_state(), runner));
  return path;
}

void Runner::resume(const std::string& checkpoint_path_in) {
  const CheckpointFile f = read_checkpoint(checkpoint_path_in);
  if (config_hash(impl_->config_text) != f.config_hash) {
    // Another version of soydem reads the same config into other text (keys added since, with
    // their defaults): the checkpoint is then refused for that, not as "a different config" (it
    // told a user who had resumed with the stored config alone to do just that).
    std::string reread;
    try {
      reread = resolved_yaml(load_scenario_text(f.config_text, f.path + " (stored config)").resolved);
    } catch (const Error& e) {
      reread = std::string("(this version cannot read it: ") + e.what() + ")";
    }
    if (reread != f.config_text) {
      std::istringstream a(f.config_text), b(reread);
      std::string la, lb;
      int line = 0;
      while (true) {
        ++line;
        const bool more_a = static_cast<bool>(std::getline(a, la)), more_b = static_cast<bool>(std::getline(b, lb));
        if (!more_a && !more_b) break;
        if (!more_a) la = "(its end)";
        if (!more_b) lb = "(its end)";
        if (la != lb) break;
      }
      throw Error(fmt::format(
          "checkpoint '{}' was written by another version of soydem, which read the config differently (line {} of "
          "the stored config is '{}', this version reads '{}'); a checkpoint continues only with the version that "
          "wrote it: start the run anew, or resume it with that version",
          f.path, line, shown(la), shown(lb)));
    }
    throw Error(fmt::format(
        "checkpoint '{}' was written for a different config (its config hash differs from that of '{}'); "
        "resume it with 'soydem run --resume' alone (the config is stored in the checkpoint) or start a new run",
        f.path, sc_.source));
  }
  // A wall mesh or sphere table changed since the checkpoint: the stored state belongs to the old
  // one (triangles, masses), and continuing would not be the same run.
  for (const InputFile& stored : f.input_files)
    for (const InputFile& now : sc_.input_files)
      if (now.key == stored.key && now.hash != stored.hash)
        throw Error(fmt::format(
            "checkpoint '{}': the file '{}' ('{}' of its config) has changed since the checkpoint was written (its "
            "contents differ from those the run was started with); the run cannot continue with another file. "
            "Restore the file, or start a new run",
            f.path, now.path, stored.key));
  try {
    sc_.sim->restore_state(f.sim_state);
  } catch (const Error& e) {
    throw Error(fmt::format("checkpoint '{}': {}", f.path, e.what()));
  }
  Reader r{f.runner_state, fmt::format("checkpoint '{}' (output schedule)", f.path)};
  if (r.get<std::uint32_t>() != kRunnerStateVersion) throw Error(r.what + ": unknown version");
  impl_->next_traj = r.get<double>();
  impl_->next_contact = r.get<double>();
  impl_->next_vtk = r.get<double>();
  impl_->next_checkpoint = r.get<double>();
  impl_->next_snapshot = r.get<std::uint64_t>();
  vtk_frame_ = r.get<std::int32_t>();
  std::optional<std::uint64_t>* csv_bytes[4] = {&impl_->traj_bytes, &impl_->contact_bytes, &impl_->region_bytes,
                                                 &impl_->sink_bytes};
  std::uint64_t* csv_rows[4] = {&impl_->traj_rows, &impl_->contact_rows, &impl_->region_rows, &impl_->sink_rows};
  for (int k = 0; k < 4; ++k) {
    const bool active = r.get<std::uint8_t>() != 0;
    const auto bytes = r.get<std::uint64_t>();
    const auto rows = r.get<std::uint64_t>();
    *csv_bytes[k] = active ? std::optional<std::uint64_t>(bytes) : std::nullopt;
    *csv_rows[k] = rows;
  }
  const auto n_sinks = r.get<std::uint64_t>();
  if (n_sinks != sc_.sinks.size()) throw Error(r.what + ": the number of sinks differs");
  for (auto& c : impl_->sink_counts) c = r.get<std::uint64_t>();
  impl_->next_region = r.get<double>();
  impl_->next_region_time = r.get<std::uint64_t>();
  impl_->last_region_row = r.get<double>();
  if (r.get<std::uint64_t>() != sc_.timed_factories.size()) throw Error(r.what + ": the number of factories differs");
  for (std::size_t k = 0; k < sc_.timed_factories.size(); ++k) {
    impl_->factory_inserted[k] = r.get<std::uint64_t>();
    std::istringstream rng(r.get_str());
    rng >> impl_->factory_rng[k];
    if (!rng) throw Error(r.what + ": a factory's random state is damaged");
  }
  const auto n = r.get<std::uint64_t>();
  impl_->pvd.reset();
  if (n > 0) {
    impl_->pvd = std::make_unique<io::PvdCollection>((fs::path(out_dir_) / "series.pvd").string());
    for (std::uint64_t i = 0; i < n; ++i) {
      const double t = r.get<double>();
      const std::string file = r.get_str();
      const int part = r.get<std::int32_t>();
      const std::string group = r.get_str();
      const std::string name = r.get_str();
      // The series is continued, so its frames must be here: resumed into another folder
      // (--out), the message was "'.../series.pvd': data set '...' does not exist".
      const fs::path frame = fs::path(out_dir_) / file;
      std::error_code ec;
      if (!fs::exists(frame, ec))
        throw Error(fmt::format("cannot resume: the ParaView series of the checkpoint lists '{}', which is not in "
                                "'{}': resume in the run's own folder (the default of --resume), or in a copy of "
                                "all of it",
                                file, out_dir_));
      impl_->pvd->add(t, frame.string(), part, group, name);
      if (part == 1) {
        // The walls as that file shows them (their motion is prescribed), so that the resumed
        // run lists it again where the uninterrupted run would.
        impl_->walls_frame = frame.string();
        impl_->walls_frame_poses.clear();
        for (const auto& w : sc_.sim->wall_groups()) impl_->walls_frame_poses.push_back(w.pose_at(t));
      }
    }
  }
  const auto seed = r.get<std::uint64_t>();
  if (seed != sc_.seed) throw Error(r.what + ": the random seed differs");
  impl_->next_walls = r.get<double>();
  const bool walls_active = r.get<std::uint8_t>() != 0;
  const auto walls_bytes = r.get<std::uint64_t>();
  impl_->walls_rows = r.get<std::uint64_t>();
  impl_->walls_bytes = walls_active ? std::optional<std::uint64_t>(walls_bytes) : std::nullopt;
  for (auto& m : impl_->sink_mass) m = r.get<double>();
  if (r.pos != r.b.size()) throw Error(r.what + ": extra bytes");
  impl_->resumed = true;
}

// ---------------------------------------------------------------------------------------
// The run loop.

RunReport Runner::run(const StopPredicate& stop, const StepObserver& observe) {
  Simulation& sim = *sc_.sim;
  const bool resumed = impl_->resumed;
  impl_->resumed = false;
  impl_->warnings = sc_.warnings;  // the loader's (printed when it loaded the config), then this session's
  if (!resumed) sim.prepare();
  const OutputSpec& o = sc_.outputs;
  const fs::path dir(out_dir_);
  if (o.trajectory_interval > 0 && !impl_->trajectories)
    impl_->trajectories = std::make_unique<SeriesCsv>(dir / "trajectories.csv", kTrajectoryHeader,
                                                      resumed ? impl_->traj_bytes : std::nullopt, impl_->traj_rows);
  if (o.contact_interval > 0 && !impl_->contacts)
    impl_->contacts = std::make_unique<SeriesCsv>(dir / "contacts.csv", kContactHeader,
                                                  resumed ? impl_->contact_bytes : std::nullopt, impl_->contact_rows);
  const bool counting = !sc_.regions.empty() || !sc_.sinks.empty();
  if (counting && !impl_->regions)
    impl_->regions = std::make_unique<SeriesCsv>(dir / "regions.csv", region_header(sc_),
                                                 resumed ? impl_->region_bytes : std::nullopt, impl_->region_rows);
  if (!sc_.sinks.empty() && !impl_->sinks)
    impl_->sinks = std::make_unique<SeriesCsv>(dir / "sinks.csv", kSinkHeader,
                                               resumed ? impl_->sink_bytes : std::nullopt, impl_->sink_rows);
  if (o.walls_interval > 0 && !impl_->walls)
    impl_->walls = std::make_unique<SeriesCsv>(dir / "walls.csv", kWallsHeader,
                                               resumed ? impl_->walls_bytes : std::nullopt, impl_->walls_rows);
  StopSignals signals(opt_.handle_signals);
  const bool tty = isatty(fileno(stderr));
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0;
  const double t_start = sim.time();
  const std::int64_t step_start = sim.step_count();
  const std::int64_t rebuilds_start = sim.neighbour_rebuilds();
  RunReport rep;
  rep.resumed = resumed;
  rep.ended_by = "duration";
  const double t_end = sc_.duration;
  const double eps = 0.5 * sim.dt();
  const double ck_every = impl_->checkpoint_every;

  auto remember_good = [&]() {
    if (!opt_.keep_last_good_state) return;
    sim.save_state(impl_->last_good_sim);
    runner_state(impl_->last_good_runner);
    impl_->last_good_step = sim.step_count();
    impl_->last_good_time = sim.time();
  };
  auto require_sane = [&]() {
    const std::string m = find_blowup(true);
    if (!m.empty()) stop_on_blowup(m);
  };

  // Sinks: every step, bodies whose centre is in a sink are removed and logged (each counts
  // in the first sink that holds it).
  std::vector<int> sink_of;
  auto apply_sinks = [&]() {
    if (sc_.sinks.empty()) return;
    const BodyArrays& b = sim.bodies();
    sink_of.assign(b.size(), -1);
    bool any = false;
    for (std::size_t i = 0; i < b.size(); ++i)
      for (std::size_t k = 0; k < sc_.sinks.size(); ++k)
        if (sc_.sinks[k].contains(b.position[i])) {
          sink_of[i] = static_cast<int>(k);
          any = true;
          break;
        }
    if (!any) return;
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (sink_of[i] < 0) continue;
      ++impl_->sink_counts[sink_of[i]];
      impl_->sink_mass[sink_of[i]] += b.mass[i];
      const Vec3& x = b.position[i];
      const Vec3& v = b.velocity[i];
      impl_->sinks->row({sim.time(), sc_.sinks[sink_of[i]].name, static_cast<long long>(b.id[i]), x.x(), x.y(), x.z(),
                         v.x(), v.y(), v.z(), b.mass[i]});
    }
    sim.remove_bodies([&](std::size_t slot) { return sink_of[slot] >= 0; });
  };
  // Factories with a rate: the first particle at `start`, then one every 1/rate; a particle
  // that finds no room is tried again at the next step.
  std::vector<Vec3> centres;
  std::vector<double> radii;
  auto insert_due = [&]() {
    const double t = sim.time();
    bool gathered = false;
    for (std::size_t k = 0; k < sc_.timed_factories.size(); ++k) {
      const TimedFactory& f = sc_.timed_factories[k];
      const std::uint64_t total = f.templates.size();
      std::uint64_t& done = impl_->factory_inserted[k];
      if (done >= total || t + eps < f.start) continue;
      const auto target = std::min<std::uint64_t>(
          total, static_cast<std::uint64_t>(std::floor((t + eps - f.start) * f.rate)) + 1);
      if (done >= target) continue;
      if (!gathered) {
        const BodyArrays& b = sim.bodies();
        centres = b.position;
        radii.resize(b.size());
        for (std::size_t i = 0; i < b.size(); ++i) radii[i] = sim.templates()[b.template_index[i]].bounding_radius;
        gathered = true;
      }
      while (done < target) {
        const int tmpl = f.templates[done];
        const double r = sim.templates()[tmpl].bounding_radius;
        const auto p = place_one(f.region, r, centres, radii, &sim.wall_groups(), f.gap, impl_->factory_rng[k]);
        if (!p) break;
        sim.add_body(tmpl, p->position, p->orientation, f.velocity);
        centres.push_back(p->position);
        radii.push_back(r);
        ++done;
      }
    }
  };
  auto region_row = [&]() {
    const double t = sim.time();
    std::vector<SeriesCsv::Cell> cells{t, static_cast<long long>(sim.bodies().size())};
    for (std::size_t c : count_in_each_box(sim.bodies().position, sc_.regions)) cells.push_back(static_cast<long long>(c));
    for (std::uint64_t c : impl_->sink_counts) cells.push_back(static_cast<long long>(c));
    impl_->regions->row(cells);
    impl_->last_region_row = t;
  };
  auto regions_due = [&](double t) {
    if (!impl_->regions) return false;
    if (!o.region_times.empty()) return impl_->next_region_time < o.region_times.size() && t + eps >= o.region_times[impl_->next_region_time];
    return o.region_interval > 0 && t + eps >= impl_->next_region;
  };

  auto outputs_due = [&]() {
    const double t = sim.time();
    if (regions_due(t)) {
      region_row();
      if (!o.region_times.empty())
        while (impl_->next_region_time < o.region_times.size() && t + eps >= o.region_times[impl_->next_region_time])
          ++impl_->next_region_time;
      else
        while (t + eps >= impl_->next_region) impl_->next_region += o.region_interval;
    }
    const bool traj = impl_->trajectories && t + eps >= impl_->next_traj;
    const bool cont = impl_->contacts && t + eps >= impl_->next_contact;
    const bool walls = impl_->walls && t + eps >= impl_->next_walls;
    const bool vtk = o.vtk_interval > 0 && t + eps >= impl_->next_vtk;
    const bool snap = impl_->next_snapshot < o.snapshot_times.size() && t + eps >= o.snapshot_times[impl_->next_snapshot];
    if (!(traj || cont || walls || vtk || snap)) return;
    require_sane();  // never write a blown-up state
    if (walls) {
      for (const WallGroup& g : sim.wall_groups())
        impl_->walls->row({t, g.name, g.force.x(), g.force.y(), g.force.z(), g.torque.x(), g.torque.y(), g.torque.z(),
                           g.pose.translation.x(), g.pose.translation.y(), g.pose.translation.z()});
      impl_->next_walls += o.walls_interval;
    }
    if (traj) {
      const BodyArrays& b = sim.bodies();
      for (std::size_t i = 0; i < b.size(); ++i) {
        const Vec3 w = sim.angular_velocity(i);
        const Quat& q = b.orientation[i];
        impl_->trajectories->row({t, static_cast<long long>(b.id[i]), b.position[i].x(), b.position[i].y(),
                                  b.position[i].z(), b.velocity[i].x(), b.velocity[i].y(), b.velocity[i].z(), q.w(),
                                  q.x(), q.y(), q.z(), w.x(), w.y(), w.z()});
      }
      impl_->next_traj += o.trajectory_interval;
    }
    if (cont) {
      const BodyArrays& b = sim.bodies();
      for (const auto& c : sim.particle_contacts()) {
        impl_->contacts->row({t, "particle", static_cast<long long>(b.id[c.body_a]),
                              static_cast<long long>(b.id[c.body_b]), c.sphere_a - b.first_sphere[c.body_a],
                              c.sphere_b - b.first_sphere[c.body_b], c.overlap, c.force.x(), c.force.y(), c.force.z(),
                              c.point.x(), c.point.y(), c.point.z()});
      }
      for (const auto& c : sim.wall_contacts())
        impl_->contacts->row({t, "wall", static_cast<long long>(b.id[c.body]), sim.wall_groups()[c.group].name,
                              c.sphere - b.first_sphere[c.body], static_cast<long long>(c.feature), c.overlap,
                              c.force.x(), c.force.y(), c.force.z(), c.point.x(), c.point.y(), c.point.z()});
      impl_->next_contact += o.contact_interval;
    }
    if (vtk) {
      write_vtk_frame();
      impl_->next_vtk += o.vtk_interval;
    }
    while (impl_->next_snapshot < o.snapshot_times.size() && t + eps >= o.snapshot_times[impl_->next_snapshot]) {
      write_snapshot((dir / fmt::format("snapshot_{:.4f}s.png", o.snapshot_times[impl_->next_snapshot])).string());
      ++impl_->next_snapshot;
    }
  };

  // The CSV files closed with the rows written so far, and this session's figures (at the end of
  // a run and after a blow-up alike).
  // One that cannot be finished (a full disk) does not keep the others open: the first error is
  // thrown after all are closed.
  auto close_csv_files = [&] {
    std::optional<Error> failed;
    for (auto* csv : {&impl_->trajectories, &impl_->contacts, &impl_->regions, &impl_->sinks, &impl_->walls}) {
      try {
        if (*csv) (*csv)->finish();
      } catch (const Error& e) {
        if (!failed) failed = e;
      }
      csv->reset();
    }
    if (failed) throw *failed;
  };
  // The particles and spheres each step moved, summed: a run whose sinks or factories change
  // the count (a conveyor that empties into a bin) was rated by the count at its end (0).
  double particle_steps = 0, sphere_steps = 0;
  auto report_speed = [&](std::int64_t steps) {
    rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rep.simulated_time = sim.time();
    rep.steps = steps;
    rep.steps_per_s = rep.wall_time > 0 ? rep.steps / rep.wall_time : 0;
    rep.particle_steps_per_s = rep.wall_time > 0 ? particle_steps / rep.wall_time : 0;
    rep.sphere_steps_per_s = rep.wall_time > 0 ? sphere_steps / rep.wall_time : 0;
    rep.neighbour_rebuilds = std::max<std::int64_t>(0, sim.neighbour_rebuilds() - rebuilds_start);
  };
  // A run that ends with an error: summary.json says how, as far as it can still be written
  // (the error itself goes on to the caller).
  auto summarise_error = [&](const std::string& message) {
    rep.ended_by = "error: " + message;
    report_speed(sim.step_count() - step_start);
    rep.warnings = impl_->warnings;
    try {
      write_summary(rep);
    } catch (const std::exception&) {
    }
  };
  bool empty_from_start = false;  // warned about at the start
  bool stepping = false;          // past the start checks
  // A blow-up ends the run with summary.json all the same (docs/running.md): ended_by says
  // "blow-up: ..." with the message, results.blowup where it happened.
  try {
    if (!resumed) {
      if (sim.step_count() == 0) check_initial_overlaps();
      impl_->next_traj = impl_->next_contact = impl_->next_vtk = impl_->next_walls = sim.time();
      impl_->next_checkpoint = sim.time() + ck_every;
      impl_->next_region = sim.time();
      impl_->next_region_time = 0;
      // Initial state: a NaN or runaway given in the config is reported before anything runs.
      const std::string m = find_blowup(false);
      if (!m.empty()) throw BlowUpError(m);
      empty_from_start = sim.bodies().size() == 0 && sc_.timed_factories.empty();
      if (empty_from_start)
        warn(fmt::format("{}: the run has no particles: the config lists none and no factory makes any (only the "
                         "walls move)",
                         sc_.source));
      insert_due();
      apply_sinks();
      // The counts at the start, whatever the schedule.
      if (impl_->regions && !regions_due(sim.time())) region_row();
      outputs_due();
    }
    remember_good();
    stepping = true;
    while (sim.time() + eps < t_end) {
      try {
        sim.step();
        particle_steps += static_cast<double>(sim.bodies().size());
        sphere_steps += static_cast<double>(sim.spheres().size());
      } catch (const NonFiniteStateError& e) {
        // Found inside the step (it went non-finite within one, e.g. under an absurd gravity):
        // reported as the checks between steps report it, with the last good state (it was a
        // plain error: exit status 2, no last_good_state, no config file named).
        const std::string m = find_blowup(false);
        stop_on_blowup(m.empty() ? fmt::format("{}: {}", sc_.source, e.what()) : m);
      }
      insert_due();
      apply_sinks();
      if (observe) observe(sim);
      if (opt_.blowup_check_every > 0 && sim.step_count() % opt_.blowup_check_every == 0) {
        require_sane();
        remember_good();
      }
      outputs_due();
      if (stop) {
        const std::string why = stop(sim);
        if (!why.empty()) {
          rep.ended_by = why;
          break;
        }
      }
      if (ck_every > 0 && sim.time() + eps >= impl_->next_checkpoint) {
        require_sane();
        while (sim.time() + eps >= impl_->next_checkpoint) impl_->next_checkpoint += ck_every;
        rep.checkpoint = write_checkpoint();
      }
      if (g_stop_signal != 0 && opt_.handle_signals) {
        rep.signal = g_stop_signal;
        require_sane();
        const char* name = rep.signal == SIGINT ? "SIGINT" : rep.signal == SIGTERM ? "SIGTERM" : "?";
        if (opt_.checkpoint_on_signal) {
          rep.checkpoint = write_checkpoint();
          rep.ended_by = fmt::format("signal {} at t = {:.6g} s (checkpoint written; continue with: soydem run --resume {})",
                                     name, sim.time(), out_dir_);
        } else {
          rep.ended_by = fmt::format("signal {} at t = {:.6g} s", name, sim.time());
        }
        break;
      }
      if (!opt_.quiet) {
        const auto now = std::chrono::steady_clock::now();
        const double since = std::chrono::duration<double>(now - last_print).count();
        if (since >= opt_.progress_every_s) {
          last_print = now;
          const double wall = std::chrono::duration<double>(now - t0).count();
          const double steps = static_cast<double>(sim.step_count() - step_start);
          const double frac = (sim.time() - t_start) / std::max(1e-300, t_end - t_start);
          const std::string line = fmt::format(
              "t = {:.4g} / {:.4g} s ({:.1f} %) | {:.0f} steps/s | {:.3g} particle-steps/s | ETA {} | {} particles | {} "
              "contacts",
              sim.time(), t_end, 100 * frac, steps / wall, steps * static_cast<double>(sim.bodies().size()) / wall,
              format_duration(wall * (1 - frac) / std::max(frac, 1e-9)), sim.bodies().size(),
              sim.touching_contact_count());
          if (tty)
            print_to_stderr(fmt::format("\r{}\x1b[K", line));
          else
            print_to_stderr(fmt::format("progress: {}\n", line));
        }
      }
    }
    require_sane();
  } catch (const BlowUpError& e) {
    if (tty && !opt_.quiet) print_to_stderr("\n");
    close_csv_files();
    rep.ended_by = std::string("blow-up: ") + e.what();
    rep.warnings = impl_->warnings;
    // The engine is back at the last good state (simulated_time_s, total_steps); where it blew
    // up is results.blowup, the steps done this session count up to the blow-up.
    const bool restored = impl_->blowup_step >= 0;
    report_speed((restored ? impl_->blowup_step : sim.step_count()) - step_start);
    rep.results["blowup"] = {{"time_s", restored ? impl_->blowup_time : sim.time()},
                             {"step", restored ? impl_->blowup_step : sim.step_count()},
                             {"last_good_state", impl_->last_good_step >= 0
                                                     ? nlohmann::json((dir / "last_good_state.ckpt").string())
                                                     : nlohmann::json(nullptr)}};
    impl_->blowup_step = -1;
    try {
      write_summary(rep);
    } catch (const Error& w) {
      throw BlowUpError(fmt::format("{} (summary.json could not be written: {})", e.what(), w.what()));
    }
    throw;
  } catch (const Error& e) {
    // An output that cannot be written (a full disk) or a rig's error during the steps: the other
    // files are finished with the rows written so far and summary.json says how the run ended,
    // as far as they can still be written; the error goes on to the caller.
    if (!stepping) throw;
    if (tty && !opt_.quiet) print_to_stderr("\n");
    try {
      close_csv_files();
    } catch (const Error&) {
    }
    summarise_error(e.what());
    throw;
  } catch (const std::bad_alloc&) {
    // The neighbour and contact lists grow with the packing: a bed that fitted at the start may
    // not fit when it is compressed. The rows written so far are kept.
    if (tty && !opt_.quiet) print_to_stderr("\n");
    const std::int64_t step = sim.step_count();
    const double t = sim.time();
    const std::size_t bodies = sim.bodies().size(), candidates = sim.candidate_pair_count();
    try {
      close_csv_files();
    } catch (const Error&) {
    }
    const std::string message = fmt::format(
        "{}: out of memory while running, at step {} (t = {:.6g} s), with {} particles and {} candidate contact pairs; "
        "the output rows written so far are kept. Use fewer particles, or a machine with more memory",
        sc_.source, step, t, bodies, candidates);
    summarise_error(message);
    throw OutOfMemoryError(message);
  }
  if (tty && !opt_.quiet) print_to_stderr("\n");
  // A final checkpoint (before the CSV files are closed, so it records their positions):
  // resuming a finished run then only rewrites the last frame.
  // The counts at the end (not for an interrupted run: its continuation writes them).
  if (rep.signal == 0 && impl_->regions && impl_->last_region_row != sim.time()) region_row();
  if (rep.signal == 0 && ck_every > 0) rep.checkpoint = write_checkpoint();
  try {
    close_csv_files();
  } catch (const Error& e) {
    // The last rows could not be written (a full disk): summary.json says so, if it can be written.
    summarise_error(e.what());
    throw;
  }
  if (!sc_.sinks.empty()) {
    nlohmann::json sinks = nlohmann::json::object();
    nlohmann::json mass = nlohmann::json::object();
    for (std::size_t k = 0; k < sc_.sinks.size(); ++k) {
      sinks[sc_.sinks[k].name] = impl_->sink_counts[k];
      mass[sc_.sinks[k].name] = impl_->sink_mass[k];
    }
    rep.results["sinks"] = sinks;
    rep.results["sink_mass_kg"] = mass;
  }
  if (!sc_.timed_factories.empty()) {
    nlohmann::json f = nlohmann::json::object();
    for (std::size_t k = 0; k < sc_.timed_factories.size(); ++k) {
      const TimedFactory& tf = sc_.timed_factories[k];
      f[tf.name] = {{"inserted", impl_->factory_inserted[k]}, {"requested", tf.templates.size()}};
      if (impl_->factory_inserted[k] < tf.templates.size() && sim.time() + eps >= tf.start +
          static_cast<double>(tf.templates.size() - 1) / tf.rate)
        warn(fmt::format("factory '{}' inserted {} of {} particles (no room left in its region)", tf.name,
                         impl_->factory_inserted[k], tf.templates.size()));
    }
    rep.results["factories"] = f;
  }
  // A run that ends with no particles measured nothing at the end (a sink that removed them
  // all, factories that found no room); a run that had none from the start was warned about then.
  if (sim.bodies().size() == 0 && rep.signal == 0 && !empty_from_start) {
    std::string why;
    for (std::size_t k = 0; k < sc_.sinks.size(); ++k)
      if (impl_->sink_counts[k] > 0)
        why += fmt::format("{}sink '{}' removed {}", why.empty() ? "" : ", ", sc_.sinks[k].name, impl_->sink_counts[k]);
    warn(fmt::format("{}: the run ended at t = {:.6g} s with no particles left{}; the end-of-run results describe an "
                     "empty scene",
                     sc_.source, sim.time(), why.empty() ? std::string() : " (" + why + ")"));
  }
  if (!sc_.regions.empty()) {
    nlohmann::json regions = nlohmann::json::object();
    const auto counts = count_in_each_box(sim.bodies().position, sc_.regions);
    for (std::size_t k = 0; k < sc_.regions.size(); ++k) regions[sc_.regions[k].name] = counts[k];
    rep.results["regions"] = regions;
  }
  // Total force and torque the particles exert on each wall group at the end (the torque about
  // the origin of the group's frame), e.g. the push on a plugboard.
  if (!sim.wall_groups().empty()) {
    nlohmann::json walls = nlohmann::json::object();
    for (std::size_t g = 0; g < sim.wall_groups().size(); ++g) {
      const WallGroup& w = sim.wall_groups()[g];
      std::string key = w.name.empty() ? fmt::format("group_{}", g) : w.name;
      if (walls.contains(key)) key = fmt::format("{}_{}", key, g);
      walls[key] = {{"force_N", {w.force.x(), w.force.y(), w.force.z()}},
                    {"torque_Nm", {w.torque.x(), w.torque.y(), w.torque.z()}}};
    }
    rep.results["walls"] = walls;
  }
  // Always end the series on the final state, once: when the last interval's frame is of this
  // very step (a duration that is a multiple of the interval) it is that state already, and a
  // second frame of the same time was written. An interrupted run does not, so that its resumed
  // continuation writes the same frames as an uninterrupted run.
  const bool final_frame_written =
      impl_->pvd && !impl_->pvd->entries().empty() && impl_->pvd->entries().back().time == sim.time();
  if (o.vtk_interval > 0 && rep.signal == 0 && !final_frame_written) write_vtk_frame();
  report_speed(sim.step_count() - step_start);
  rep.warnings = impl_->warnings;
  return rep;
}

void Runner::write_summary(const RunReport& r) const {
  const Simulation& sim = *sc_.sim;
  // Keys in the order written (the config in its own order).
  nlohmann::ordered_json j;
  j["software"] = {{"name", "soydem"}, {"version", SOYDEM_VERSION}};
  j["scenario"] = sc_.source;
  j["config"] = sc_.resolved;
  j["threads"] = omp_get_max_threads();
  j["time_step"] = {{"dt_s", sim.dt()},
                    {"method", sim.time_step_info().method},
                    {"critical_time_s", sim.time_step_info().limit},
                    {"fraction_of_critical", sim.time_step_info().fraction}};
  j["contact_model"] = {{"law", to_string(sim.settings().contact.normal)},
                        {"rolling", to_string(sim.settings().contact.rolling)},
                        {"multi_contact", to_string(sim.settings().contact.multi_contact)},
                        {"attractive_normal_force", sim.settings().contact.attractive_normal_force}};
  j["particles"] = sim.bodies().size();
  j["spheres"] = sim.spheres().size();
  j["simulated_time_s"] = r.simulated_time;
  j["total_steps"] = sim.step_count();
  j["wall_time_s"] = r.wall_time;
  j["steps"] = r.steps;
  j["steps_per_s"] = r.steps_per_s;
  j["particle_steps_per_s"] = r.particle_steps_per_s;
  j["sphere_steps_per_s"] = r.sphere_steps_per_s;
  // How often the lists were rebuilt, as LIGGGHTS' "Neighbor list builds": a skin too small for
  // the speeds (or a fast wall) shows as a build every few steps.
  j["neighbour_lists"] = {{"skin_m", sim.skin()}, {"rebuilds", r.neighbour_rebuilds}};
  j["ended_by"] = r.ended_by;
  j["resumed"] = r.resumed;
  j["checkpoint"] = r.checkpoint.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.checkpoint);
  j["warnings"] = r.warnings;
  j["results"] = nlohmann::ordered_json::parse(r.results.dump());
  io::write_file_atomically(fs::path(out_dir_) / "summary.json", j.dump(2) + "\n");
}

}  // namespace soydem
