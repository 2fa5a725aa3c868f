#include "cdpr/trajectory/gcode_interpreter.hpp"

// GCC 12 reports a false -Wrestrict inside std::string concatenation at -O3 (GCC bug 105329).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include <algorithm>
#include <array>
#include <functional>
#include <map>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>

#include "cdpr/trajectory/gcode_tokenizer.hpp"

namespace cdpr {

std::string GcodeError::to_string() const {
  return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
}

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string fmt(double value, int digits = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  return buf;
}

std::string word_text(const GcodeWord& w) { return std::string(w.text); }

struct Modal {
  int motion = -1;  // 0..3, -1 none
  int plane = 17;
  bool inches = false;
  bool incremental = false;
  bool blending = true;
  double tolerance = 0.0;   // [m]
  double feed = 0.0;        // [m/s], 0 = none yet
  Vec3 position = Vec3::Zero();
  Vec3 angles_deg = Vec3::Zero();
  double tool = 0.0;        // [m]
  bool jet = false;
  bool ended = false;
  int system = 1;              // 1..9 = G54 .. G59.3
  Vec3 origin = Vec3::Zero();  // [m] of the active system, F_b
  double rotation = 0.0;       // [rad] of the active system, about z
  double cos_r = 1.0;
  double sin_r = 0.0;
  Vec3 shift = Vec3::Zero();   // [m] G92 offset, program axes
};

// Numbered parameters of the work offsets (LinuxCNC numbering), values in mm and degrees.
constexpr int kParamG92Enabled = 5210;  // 1 while a G92 offset is applied
constexpr int kParamG92 = 5211;         // x, y, z of the G92 offset
constexpr int kParamSystem = 5220;      // active system 1..9
constexpr int kParamPosition = 5420;    // x y z a b c of the current point, program coordinates
int system_base(int system) { return 5201 + 20 * system; }  // x y z a b c u v w R of G54 = 5221..
constexpr int kRotationIndex = 9;       // R (rotation about z) after x y z a b c u v w

// Parameter store: numbered #1..#5602, named locals per call level and _globals.
class Parameters {
 public:
  Parameters() : numbered_(kGcodeParameterCount, 0.0) { scopes_.emplace_back(); }
  [[nodiscard]] double get(int index) const { return numbered_[static_cast<std::size_t>(index)]; }
  void set(int index, double value) { numbered_[static_cast<std::size_t>(index)] = value; }
  [[nodiscard]] bool named(std::string_view name, double& value) const {
    const auto& map = !name.empty() && name.front() == '_' ? globals_ : scopes_.back();
    const auto it = map.find(name);
    if (it == map.end()) return false;
    value = it->second;
    return true;
  }
  void set_named(const std::string& name, double value) {
    auto& map = !name.empty() && name.front() == '_' ? globals_ : scopes_.back();
    map[name] = value;
  }
  void push_scope() { scopes_.emplace_back(); }
  void pop_scope() {
    if (scopes_.size() > 1) scopes_.pop_back();
  }

 private:
  using Map = std::map<std::string, double, std::less<>>;
  std::vector<double> numbered_;
  Map globals_;
  std::vector<Map> scopes_;
};

class Interpreter final : public GcodeParameterReader {
 public:
  Interpreter(std::string_view name, const CellModel& cell, const Pose& start, double start_tool,
              const GcodeOptions& options, GcodeProgram& program, std::vector<GcodeError>& errors)
      : name_(name), cell_(cell), options_(options), program_(program), errors_(errors) {
    modal_.position = start.position;
    modal_.angles_deg = rpy_from_rotation(start.rotation) / kDeg;
    modal_.tool = start_tool;
    modal_.blending = options.start_blending;
    modal_.tolerance = options.default_blend_tolerance;
    const AngularScale machine = AngularScale::from_limits(cell.motion, cell.tool_axis.speed_limit);
    scale_ = machine;
    if (cell.cleaning_motion.linear_speed > 0.0) {
      const AngularScale cleaning =
          AngularScale::from_limits(cell.cleaning_motion, cell.tool_axis.speed_limit);
      scale_.rotation = std::max(scale_.rotation, cleaning.rotation);
      scale_.tool_axis = std::max(scale_.tool_axis, cleaning.tool_axis);
    }
    for (const WorkOffset& w : cell.work_offsets) {
      if (w.system < 1 || w.system > 9) continue;
      const int base = system_base(w.system);
      for (int k = 0; k < 3; ++k) parameters_.set(base + k, w.origin(k) * 1000.0);
      parameters_.set(base + kRotationIndex, w.rotation / kDeg);
    }
    select_system(1);
  }

  // GcodeParameterReader
  [[nodiscard]] double numbered(int index) const override {
    if (index >= kParamPosition && index < kParamPosition + 3) {
      return program_point(modal_.position)(index - kParamPosition) / length_factor();
    }
    if (index >= kParamPosition + 3 && index < kParamPosition + 6) {
      return modal_.angles_deg(index - kParamPosition - 3);
    }
    return parameters_.get(index);
  }
  [[nodiscard]] bool named(std::string_view name, double& value) const override {
    return parameters_.named(name, value);
  }
  Parameters& parameters() { return parameters_; }
  void set_context(std::string context) { context_ = std::move(context); }
  [[nodiscard]] std::size_t step_count() const { return program_.steps.size(); }

  [[nodiscard]] bool ended() const { return modal_.ended; }

  void error(int line, int column, std::string message) {
    errors_.push_back({std::string(name_), line, column, std::move(message) + context_});
  }

  // Returns false on an error in this line (reported).
  bool line(int line_no, const std::vector<GcodeWord>& words);

 private:
  [[nodiscard]] double length_factor() const { return modal_.inches ? 0.0254 : 0.001; }  // [m/unit]
  [[nodiscard]] const MotionLimits& active_limits() const {
    return modal_.jet && cell_.cleaning_motion.linear_speed > 0.0 ? cell_.cleaning_motion
                                                                  : cell_.motion;
  }
  bool output_event(int line_no, const GcodeWord& m, const GcodeWord* p);
  void select_system(int system) {
    modal_.system = system;
    const int base = system_base(system);
    modal_.origin = Vec3(parameters_.get(base), parameters_.get(base + 1), parameters_.get(base + 2)) * 1e-3;
    modal_.rotation = parameters_.get(base + kRotationIndex) * kDeg;
    modal_.cos_r = std::cos(modal_.rotation);
    modal_.sin_r = std::sin(modal_.rotation);
    parameters_.set(kParamSystem, system);
    frame_dirty_ = true;
  }
  void set_shift(const Vec3& shift, bool store) {
    modal_.shift = shift;
    if (store) {
      for (int k = 0; k < 3; ++k) parameters_.set(kParamG92 + k, shift(k) * 1000.0);
    }
    frame_dirty_ = true;
  }
  [[nodiscard]] Vec3 rotate(const Vec3& v) const {
    return {modal_.cos_r * v.x() - modal_.sin_r * v.y(), modal_.sin_r * v.x() + modal_.cos_r * v.y(), v.z()};
  }
  [[nodiscard]] Vec3 unrotate(const Vec3& v) const {
    return {modal_.cos_r * v.x() + modal_.sin_r * v.y(), -modal_.sin_r * v.x() + modal_.cos_r * v.y(), v.z()};
  }
  // Program coordinates [m] of a cell point and back (the active system and G92 offset).
  [[nodiscard]] Vec3 program_point(const Vec3& cell_point) const {
    return unrotate(cell_point - modal_.origin) - modal_.shift;
  }
  [[nodiscard]] Vec3 cell_point(const Vec3& program) const {
    return modal_.origin + rotate(program + modal_.shift);
  }
  [[nodiscard]] bool identity_frame() const {
    return modal_.rotation == 0.0 && modal_.origin.isZero(0.0) && modal_.shift.isZero(0.0);
  }
  [[nodiscard]] std::string frame_name(bool machine) const {
    if (machine) return "G53";
    std::string s = work_offset_code(modal_.system);
    if (!modal_.shift.isZero(0.0)) s += " + G92";
    return s;
  }
  int frame_index(bool machine);
  bool set_offsets(int line_no, const GcodeWord& g10, const GcodeWord* l, const GcodeWord* p,
                   const std::optional<GcodeWord> (&value)[26]);
  bool set_g92(int line_no, const GcodeWord& g92, const std::optional<GcodeWord> (&value)[26]);
  bool motion(int line_no, int motion_code, const GcodeWord* motion_word,
              const std::optional<GcodeWord> (&value)[26], const GcodeWord* first_axis,
              bool machine);
  void push(PlanStep step, int column, std::string word) {
    program_.steps.push_back(std::move(step));
    program_.sources.push_back({program_.steps.back().line, column, std::move(word)});
  }

  std::string_view name_;
  const CellModel& cell_;
  const GcodeOptions& options_;
  GcodeProgram& program_;
  std::vector<GcodeError>& errors_;
  Modal modal_;
  AngularScale scale_;
  Parameters parameters_;
  std::string context_;       // " (in o<name> called from line N ...)" inside subroutines
  bool frame_dirty_ = true;   // offsets changed since the last frame
  int frame_ = -1;            // program_.frames index of the active system
  int machine_frame_ = -1;    // program_.frames index of G53
  std::vector<const GcodeWord*> g_words_;  // work lists of line()
  std::vector<const GcodeWord*> m_words_;
};

int Interpreter::frame_index(bool machine) {
  if (machine) {
    if (machine_frame_ < 0) {
      program_.frames.push_back(WorkFrame{0, Vec3::Zero(), 0.0, Vec3::Zero()});
      machine_frame_ = static_cast<int>(program_.frames.size()) - 1;
    }
    return machine_frame_;
  }
  if (frame_dirty_ || frame_ < 0) {
    const WorkFrame f{modal_.system, modal_.origin, modal_.rotation, modal_.shift};
    const bool same = frame_ >= 0 && program_.frames[static_cast<std::size_t>(frame_)].system == f.system &&
                      program_.frames[static_cast<std::size_t>(frame_)].origin == f.origin &&
                      program_.frames[static_cast<std::size_t>(frame_)].rotation == f.rotation &&
                      program_.frames[static_cast<std::size_t>(frame_)].shift == f.shift;
    if (!same) {
      program_.frames.push_back(f);
      frame_ = static_cast<int>(program_.frames.size()) - 1;
    }
    frame_dirty_ = false;
  }
  return frame_;
}

int letter_index(char c) { return c - 'A'; }

bool Interpreter::output_event(int line_no, const GcodeWord& m, const GcodeWord* p) {
  const int code = static_cast<int>(std::lround(m.value));
  PlanStep st;
  st.kind = StepKind::kEvent;
  st.line = line_no;
  if (code == 7 || code == 8 || code == 9) {
    if (!cell_.water_jet.present) {
      error(line_no, m.column, word_text(m) + ": the cell has no water jet");
      return false;
    }
    st.event = code == 9 ? EventKind::kJetOff : EventKind::kJetOn;
    st.output = cell_.water_jet.output;
    st.synchronized = false;
    modal_.jet = code != 9;
    push(st, m.column, word_text(m));
    return true;
  }
  // M62..M65
  if (p == nullptr) {
    error(line_no, m.column, word_text(m) + ": missing P word (digital output index)");
    return false;
  }
  if (p->value < 0.0 || p->value != std::floor(p->value) || p->value > 1e6) {
    error(line_no, p->column, word_text(*p) + ": output index must be a non-negative integer");
    return false;
  }
  const int output = static_cast<int>(p->value);
  const bool on = code == 62 || code == 64;
  st.synchronized = code == 62 || code == 63;
  st.output = output;
  bool mapped = false;
  for (std::size_t i = 0; i < cell_.magnet_outputs.size(); ++i) {
    if (cell_.magnet_outputs[i] == output) {
      st.event = on ? EventKind::kMagnetOn : EventKind::kMagnetOff;
      st.index = static_cast<int>(i);
      mapped = true;
      break;
    }
  }
  if (!mapped && cell_.water_jet.present && cell_.water_jet.output == output) {
    st.event = on ? EventKind::kJetOn : EventKind::kJetOff;
    modal_.jet = on;
    mapped = true;
  }
  if (!mapped) {
    std::string list;
    for (int o : cell_.magnet_outputs) list += " " + std::to_string(o) + " (magnet)";
    if (cell_.water_jet.present && cell_.water_jet.output >= 0) {
      list += " " + std::to_string(cell_.water_jet.output) + " (water jet)";
    }
    error(line_no, p->column,
          word_text(m) + " " + word_text(*p) + ": output " + std::to_string(output) +
              " is not mapped by the cell" + (list.empty() ? " (no outputs)" : "; mapped:" + list));
    return false;
  }
  push(st, m.column, word_text(m));
  return true;
}

bool Interpreter::motion(int line_no, int code, const GcodeWord* motion_word,
                         const std::optional<GcodeWord> (&value)[26], const GcodeWord* first_axis,
                         bool machine) {
  const GcodeWord& named = motion_word != nullptr ? *motion_word : *first_axis;
  const std::string gname = motion_word != nullptr ? word_text(*motion_word) : "G" + std::to_string(code);
  const double f = length_factor();
  auto get = [&](char c) -> const GcodeWord* {
    const auto& v = value[letter_index(c)];
    return v ? &*v : nullptr;
  };
  // Frame of this line: the active work system, or the cell's own for G53.
  const Modal saved = modal_;
  if (machine) {
    modal_.origin.setZero();
    modal_.rotation = 0.0;
    modal_.cos_r = 1.0;
    modal_.sin_r = 0.0;
    modal_.shift.setZero();
  }
  const bool identity = identity_frame();
  const bool rotated = modal_.rotation != 0.0;
  // Targets: program coordinates, then cell coordinates.
  const Vec3 start_program = program_point(modal_.position);
  Vec3 target_program = start_program;
  const char axes[3] = {'X', 'Y', 'Z'};
  const char* axis_names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (const GcodeWord* w = get(axes[k])) {
      target_program(k) = (modal_.incremental ? start_program(k) : 0.0) + w->value * f;
    }
  }
  Vec3 target = modal_.position;
  if (identity) {
    for (int k = 0; k < 3; ++k) {
      if (const GcodeWord* w = get(axes[k])) target(k) = (modal_.incremental ? modal_.position(k) : 0.0) + w->value * f;
    }
  } else if (!rotated) {
    for (int k = 0; k < 3; ++k) {
      if (get(axes[k]) != nullptr) target(k) = modal_.origin(k) + target_program(k) + modal_.shift(k);
    }
  } else if (get('X') || get('Y') || get('Z')) {
    target = cell_point(target_program);
  }
  const GcodeWord* first_xyz = get('X') ? get('X') : get('Y') ? get('Y') : get('Z');
  for (int k = 0; k < 3; ++k) {
    const GcodeWord* w = rotated ? (target(k) != modal_.position(k) ? first_xyz : nullptr) : get(axes[k]);
    if (w == nullptr) continue;
    if (!(target(k) >= cell_.workspace.min(k) - 1e-9 && target(k) <= cell_.workspace.max(k) + 1e-9)) {
      error(line_no, w->column,
            word_text(*w) + ": target " + axis_names[k] + " = " + fmt(target(k)) +
                " m is outside the workspace [" + fmt(cell_.workspace.min(k)) + ", " +
                fmt(cell_.workspace.max(k)) + "] m" +
                (identity ? std::string() : " (cell coordinates, in " + frame_name(machine) + ")"));
      modal_ = saved;
      return false;
    }
  }
  modal_ = saved;
  Vec3 angles = modal_.angles_deg;
  const char rot[3] = {'A', 'B', 'C'};
  for (int k = 0; k < 3; ++k) {
    if (const GcodeWord* w = get(rot[k])) {
      angles(k) = (modal_.incremental ? modal_.angles_deg(k) : 0.0) + w->value;
      if (std::abs(angles(k)) > 360.0) {
        error(line_no, w->column, word_text(*w) + ": angle " + fmt(angles(k)) +
                                      " deg outside [-360, 360] deg");
        return false;
      }
    }
  }
  double tool = modal_.tool;
  if (const GcodeWord* w = get('W')) {
    if (!cell_.tool_axis.present) {
      error(line_no, w->column, word_text(*w) + ": the cell has no tool axis");
      return false;
    }
    tool = (modal_.incremental ? modal_.tool : 0.0) + w->value * f;
    if (!(tool >= -1e-12 && tool <= cell_.tool_axis.stroke + 1e-12)) {
      error(line_no, w->column, word_text(*w) + ": tool axis " + fmt(tool) +
                                    " m outside its stroke [0, " + fmt(cell_.tool_axis.stroke) +
                                    "] m");
      return false;
    }
  }
  // Limits.
  const MotionLimits& lim = active_limits();
  PathLimits limits{lim.linear_speed, lim.linear_acceleration, lim.linear_jerk};
  if (code != 0) {
    if (!(modal_.feed > 0.0)) {
      error(line_no, named.column, gname + ": missing feed rate (no F word programmed before this " + gname + ")");
      return false;
    }
    if (modal_.feed > lim.linear_speed * (1.0 + 1e-9)) {
      error(line_no, named.column,
            gname + ": feed " + fmt(modal_.feed) + " m/s exceeds the " +
                (&lim == &cell_.motion ? std::string("speed limit ") : std::string("cleaning speed limit (jet on) ")) +
                fmt(lim.linear_speed) + " m/s");
      return false;
    }
    limits.speed = modal_.feed;
  }
  const Mat3 R0 = rotation_from_rpy(modal_.angles_deg * kDeg);
  const Mat3 R1 = rotation_from_rpy(angles * kDeg);
  PlanStep st;
  st.kind = StepKind::kMotion;
  st.line = line_no;
  st.limits = limits;
  st.blend_tolerance = modal_.blending ? modal_.tolerance : 0.0;
  if (code == 0 || code == 1) {
    if (get('I') || get('J') || get('K') || get('R')) {
      const GcodeWord* w = get('I') ? get('I') : get('J') ? get('J') : get('K') ? get('K') : get('R');
      error(line_no, w->column, word_text(*w) + ": unused word (only G2/G3 take I J K R)");
      return false;
    }
    st.segment = make_line(modal_.position, target, R0, R1, modal_.tool, tool, scale_, line_no);
  } else {
    // Geometry in program axes (the rotation about z keeps lengths and angles), then in F_b.
    // Plane: in-plane axes (u, v) and normal n; offsets letters.
    int iu = 0, iv = 1, in = 2;
    char lu = 'I', lv = 'J', ln = 'K';
    if (modal_.plane == 18) { iu = 2; iv = 0; in = 1; lu = 'K'; lv = 'I'; ln = 'J'; }
    if (modal_.plane == 19) { iu = 1; iv = 2; in = 0; lu = 'J'; lv = 'K'; ln = 'I'; }
    Vec3 n = Vec3::Zero();
    n(in) = 1.0;
    if (const GcodeWord* w = get(ln)) {
      error(line_no, w->column, word_text(*w) + ": unused word in the G" + std::to_string(modal_.plane) + " plane");
      return false;
    }
    const bool has_r = get('R') != nullptr;
    const bool has_ij = get(lu) != nullptr || get(lv) != nullptr;
    if (has_r && has_ij) {
      error(line_no, get('R')->column, word_text(*get('R')) + ": R and centre offsets on one arc");
      return false;
    }
    if (!has_r && !has_ij) {
      error(line_no, named.column, gname + ": arc without centre (I J K) or radius (R)");
      return false;
    }
    // Program-axis start and end: the cell points seen in the active (or G53) frame.
    const Vec3 start = machine ? modal_.position : (identity_frame() ? modal_.position : program_point(modal_.position));
    const Vec3 end = machine ? target : (identity_frame() ? target : program_point(target));
    Vec3 chord = end - start;
    chord(in) = 0.0;
    Vec3 center = start;
    if (has_r) {
      const GcodeWord& rw = *get('R');
      const double r = rw.value * f;
      const double c = chord.norm();
      if (c < 1e-9) {
        error(line_no, rw.column, word_text(rw) + ": R arc with its end point equal to its start point");
        return false;
      }
      if (std::abs(r) < 0.5 * c - 1e-9) {
        error(line_no, rw.column, word_text(rw) + ": radius " + fmt(std::abs(r)) +
                                      " m is smaller than half the chord " + fmt(0.5 * c) + " m");
        return false;
      }
      const double h = std::sqrt(std::max(0.0, r * r - 0.25 * c * c));
      const double side = (code == 3 ? 1.0 : -1.0) * (r > 0.0 ? 1.0 : -1.0);
      center = start + 0.5 * chord + side * h * n.cross(chord / c);
    } else {
      if (const GcodeWord* w = get(lu)) center(iu) += w->value * f;
      if (const GcodeWord* w = get(lv)) center(iv) += w->value * f;
    }
    Vec3 r0 = start - center;
    r0(in) = 0.0;
    Vec3 r1 = end - center;
    r1(in) = 0.0;
    const double rad0 = r0.norm();
    const double rad1 = r1.norm();
    if (rad0 < 1e-9 || rad1 < 1e-9) {
      error(line_no, named.column, gname + ": arc radius is zero (centre on the start or end point)");
      return false;
    }
    if (std::abs(rad1 - rad0) > 2e-5 && std::abs(rad1 - rad0) > 1e-3 * rad0) {
      error(line_no, named.column,
            gname + ": radius to the end of the arc (" + fmt(rad1 * 1000.0) +
                " mm) differs from the radius to its start (" + fmt(rad0 * 1000.0) + " mm)");
      return false;
    }
    double theta = std::atan2(n.dot(r0.cross(r1)), r0.dot(r1));  // (-pi, pi] CCW about n
    if (theta <= 1e-12 && (r1 - r0).norm() > 1e-9 * rad0) theta += 2.0 * std::numbers::pi;
    if ((r1 - r0).norm() <= 1e-9 * std::max(1.0, rad0)) theta = 2.0 * std::numbers::pi;  // full circle
    Vec3 normal = n;
    double sweep = theta;
    if (code == 2) {
      normal = -n;
      sweep = 2.0 * std::numbers::pi - theta;
      if (sweep <= 1e-12) sweep = 2.0 * std::numbers::pi;
    }
    if (!machine && !identity_frame()) {
      center = cell_point(center);
      normal = rotate(normal);
    }
    st.segment = make_arc(modal_.position, target, center, normal, sweep, R0, R1, modal_.tool, tool, scale_,
                          line_no);
  }
  st.segment.frame = frame_index(machine);
  modal_.position = target;
  modal_.angles_deg = angles;
  modal_.tool = tool;
  push(st, named.column, motion_word != nullptr ? word_text(*motion_word) : word_text(named));
  return true;
}

bool Interpreter::set_offsets(int line_no, const GcodeWord& g10, const GcodeWord* l,
                              const GcodeWord* p, const std::optional<GcodeWord> (&value)[26]) {
  auto get = [&](char c) -> const GcodeWord* {
    const auto& v = value[letter_index(c)];
    return v ? &*v : nullptr;
  };
  if (l == nullptr) {
    error(line_no, g10.column, word_text(g10) + ": missing L word (L2 or L20)");
    return false;
  }
  if (l->value != 2.0 && l->value != 20.0) {
    error(line_no, l->column, word_text(g10) + " " + word_text(*l) + ": unsupported (G10 L2 and G10 L20 set work offsets)");
    return false;
  }
  if (p == nullptr) {
    error(line_no, g10.column, word_text(g10) + ": missing P word (coordinate system 1..9, 0 = active)");
    return false;
  }
  if (!(p->value >= 0.0 && p->value <= 9.0) || p->value != std::floor(p->value)) {
    error(line_no, p->column, word_text(*p) + ": coordinate system must be 0 (active) or 1..9 (G54..G59.3)");
    return false;
  }
  for (char c : {'A', 'B', 'C', 'W', 'I', 'J', 'K'}) {
    if (const GcodeWord* w = get(c)) {
      error(line_no, w->column, word_text(*w) + ": unused word (G10 sets X Y Z and the rotation R)");
      return false;
    }
  }
  const int system = p->value == 0.0 ? modal_.system : static_cast<int>(p->value);
  const int base = system_base(system);
  const double f = length_factor();
  const GcodeWord* r = get('R');
  if (r != nullptr && std::abs(r->value) > 360.0) {
    error(line_no, r->column, word_text(*r) + ": rotation " + fmt(r->value) + " deg outside [-360, 360] deg");
    return false;
  }
  const char axes[3] = {'X', 'Y', 'Z'};
  if (l->value == 2.0) {
    for (int k = 0; k < 3; ++k) {
      if (const GcodeWord* w = get(axes[k])) parameters_.set(base + k, w->value * f * 1000.0);
    }
    if (r != nullptr) parameters_.set(base + kRotationIndex, r->value);
  } else {
    // L20: the origin such that the current point has the given coordinates in `system`.
    const Vec3 origin = Vec3(parameters_.get(base), parameters_.get(base + 1), parameters_.get(base + 2)) * 1e-3;
    const double old_rotation = parameters_.get(base + kRotationIndex) * kDeg;
    const double rotation = r != nullptr ? r->value * kDeg : old_rotation;
    const Vec3 d = modal_.position - origin;
    const double c0 = std::cos(old_rotation), s0 = std::sin(old_rotation);
    Vec3 w(c0 * d.x() + s0 * d.y(), -s0 * d.x() + c0 * d.y(), d.z());
    w -= modal_.shift;
    for (int k = 0; k < 3; ++k) {
      if (const GcodeWord* word = get(axes[k])) w(k) = word->value * f;
    }
    const Vec3 q = w + modal_.shift;
    const double c1 = std::cos(rotation), s1 = std::sin(rotation);
    const Vec3 o = modal_.position - Vec3(c1 * q.x() - s1 * q.y(), s1 * q.x() + c1 * q.y(), q.z());
    for (int k = 0; k < 3; ++k) parameters_.set(base + k, o(k) * 1000.0);
    parameters_.set(base + kRotationIndex, rotation / kDeg);
  }
  if (system == modal_.system) select_system(system);
  return true;
}

bool Interpreter::set_g92(int line_no, const GcodeWord& g92, const std::optional<GcodeWord> (&value)[26]) {
  auto get = [&](char c) -> const GcodeWord* {
    const auto& v = value[letter_index(c)];
    return v ? &*v : nullptr;
  };
  const int code = static_cast<int>(std::lround(g92.value * 10.0));
  if (code != 920) {
    if (code == 921) {
      set_shift(Vec3::Zero(), true);
      parameters_.set(kParamG92Enabled, 0.0);
    } else if (code == 922) {
      set_shift(Vec3::Zero(), false);
      parameters_.set(kParamG92Enabled, 0.0);
    } else {  // 923: restore from the parameters
      set_shift(Vec3(parameters_.get(kParamG92), parameters_.get(kParamG92 + 1), parameters_.get(kParamG92 + 2)) * 1e-3,
                false);
      parameters_.set(kParamG92Enabled, 1.0);
    }
    return true;
  }
  for (char c : {'A', 'B', 'C', 'W', 'I', 'J', 'K', 'R'}) {
    if (const GcodeWord* w = get(c)) {
      error(line_no, w->column, word_text(*w) + ": unused word (G92 shifts X Y Z)");
      return false;
    }
  }
  if (!get('X') && !get('Y') && !get('Z')) {
    error(line_no, g92.column, word_text(g92) + ": missing axis word (X Y Z: the coordinates of the current point)");
    return false;
  }
  const Vec3 seen = unrotate(modal_.position - modal_.origin);  // program point + shift
  Vec3 shift = modal_.shift;
  const char axes[3] = {'X', 'Y', 'Z'};
  for (int k = 0; k < 3; ++k) {
    if (const GcodeWord* w = get(axes[k])) shift(k) = seen(k) - w->value * length_factor();
  }
  set_shift(shift, true);
  parameters_.set(kParamG92Enabled, 1.0);
  return true;
}

bool Interpreter::line(int line_no, const std::vector<GcodeWord>& words) {
  std::optional<GcodeWord> value[26];
  std::vector<const GcodeWord*>& g_words = g_words_;
  std::vector<const GcodeWord*>& m_words = m_words_;
  g_words.clear();
  m_words.clear();
  const GcodeWord* first_axis = nullptr;
  for (std::size_t i = 0; i < words.size(); ++i) {
    const GcodeWord& w = words[i];
    switch (w.letter) {
      case 'N':
        if (i != 0) {
          error(line_no, w.column, word_text(w) + ": the N word must be the first word of the line");
          return false;
        }
        continue;
      case 'G': g_words.push_back(&w); continue;
      case 'M': m_words.push_back(&w); continue;
      case 'F': case 'X': case 'Y': case 'Z': case 'A': case 'B': case 'C': case 'W':
      case 'I': case 'J': case 'K': case 'R': case 'P': case 'L': {
        auto& slot = value[letter_index(w.letter)];
        if (slot) {
          error(line_no, w.column, word_text(w) + ": " + std::string(1, w.letter) +
                                       " given twice on the line (first " + word_text(*slot) + ")");
          return false;
        }
        slot = w;
        if (first_axis == nullptr && std::string_view("XYZABCW").find(w.letter) != std::string_view::npos) {
          first_axis = &w;
        }
        continue;
      }
      default:
        error(line_no, w.column, word_text(w) + ": unsupported word (letter " + std::string(1, w.letter) + ")");
        return false;
    }
  }
  // G words by modal group.
  const GcodeWord* group_motion = nullptr;
  const GcodeWord* group_nonmodal = nullptr;  // G4 G10 G53 G92 G92.1 G92.2 G92.3
  const GcodeWord* group_plane = nullptr;
  const GcodeWord* group_units = nullptr;
  const GcodeWord* group_path = nullptr;
  const GcodeWord* group_distance = nullptr;
  const GcodeWord* group_system = nullptr;
  for (const GcodeWord* g : g_words) {
    const double code10 = std::round(g->value * 10.0);
    const GcodeWord** group = nullptr;
    // Out of range before the integer conversion (found by the fuzzer: G9.8e87).
    if (!(g->value >= 0.0 && g->value < 1000.0) || std::abs(g->value * 10.0 - code10) > 1e-6) {
      error(line_no, g->column, word_text(*g) + ": unsupported G-code");
      return false;
    }
    switch (static_cast<int>(code10)) {
      case 0: case 10: case 20: case 30: group = &group_motion; break;
      case 40: case 100: case 530: case 920: case 921: case 922: case 923: group = &group_nonmodal; break;
      case 170: case 180: case 190: group = &group_plane; break;
      case 200: case 210: group = &group_units; break;
      case 540: case 550: case 560: case 570: case 580: case 590: case 591: case 592: case 593:
        group = &group_system;
        break;
      case 610: case 640: group = &group_path; break;
      case 900: case 910: group = &group_distance; break;
      default:
        error(line_no, g->column, word_text(*g) + ": unsupported G-code");
        return false;
    }
    if (*group != nullptr) {
      error(line_no, g->column, word_text(*g) + ": same modal group as " + word_text(**group) +
                                    " on the line");
      return false;
    }
    *group = g;
  }
  const int nonmodal = group_nonmodal ? static_cast<int>(std::lround(group_nonmodal->value * 10.0)) : 0;
  const GcodeWord* group_dwell = nonmodal == 40 ? group_nonmodal : nullptr;
  const GcodeWord* group_g10 = nonmodal == 100 ? group_nonmodal : nullptr;
  const GcodeWord* group_g53 = nonmodal == 530 ? group_nonmodal : nullptr;
  const GcodeWord* group_g92 = nonmodal >= 920 ? group_nonmodal : nullptr;
  const GcodeWord* group_stop = nullptr;
  const GcodeWord* group_jet = nullptr;
  const GcodeWord* group_io = nullptr;
  for (const GcodeWord* m : m_words) {
    const GcodeWord** group = nullptr;
    const bool integral = m->value == std::floor(m->value) && m->value >= 0.0 && m->value < 1000.0;
    const int code = integral ? static_cast<int>(m->value) : -1;
    switch (code) {
      case 0: case 2: case 30: group = &group_stop; break;
      case 7: case 8: case 9: group = &group_jet; break;
      case 62: case 63: case 64: case 65: group = &group_io; break;
      default:
        error(line_no, m->column, word_text(*m) + ": unsupported M-code");
        return false;
    }
    if (*group != nullptr) {
      error(line_no, m->column, word_text(*m) + ": same modal group as " + word_text(**group) +
                                    " on the line");
      return false;
    }
    *group = m;
  }
  auto get = [&](char c) -> const GcodeWord* {
    const auto& v = value[letter_index(c)];
    return v ? &*v : nullptr;
  };
  const GcodeWord* p = get('P');
  const bool g64 = group_path != nullptr && std::lround(group_path->value * 10.0) == 640;
  {
    int p_users = (group_dwell ? 1 : 0) + (group_io ? 1 : 0) + (g64 ? 1 : 0) + (group_g10 ? 1 : 0);
    if (p != nullptr && p_users == 0) {
      error(line_no, p->column, word_text(*p) + ": unused word (P goes with G4, G64 or M62-M65)");
      return false;
    }
    if (p_users > 1) {
      const GcodeWord* second = group_io ? group_io : group_g10 ? group_g10 : group_path;
      error(line_no, second->column, word_text(*second) + ": P is needed by more than one word on the line");
      return false;
    }
  }
  if (const GcodeWord* l = get('L'); l != nullptr && group_g10 == nullptr) {
    error(line_no, l->column, word_text(*l) + ": unused word (L goes with G10)");
    return false;
  }
  // G10 and G92 take the axis words of the line: no motion on it.
  const GcodeWord* offset_word = group_g10 ? group_g10 : group_g92;
  if (offset_word != nullptr && group_motion != nullptr) {
    error(line_no, group_motion->column, word_text(*group_motion) + ": motion on a line with " +
                                             word_text(*offset_word) + " (its axis words set the offset)");
    return false;
  }
  // Modal settings first (so F and the coordinates use this line's units).
  if (group_plane) modal_.plane = static_cast<int>(std::lround(group_plane->value));
  if (group_units) modal_.inches = std::lround(group_units->value) == 20;
  if (group_system) {
    const int code = static_cast<int>(std::lround(group_system->value * 10.0));
    select_system(code < 590 ? (code - 540) / 10 + 1 : code == 590 ? 6 : code - 591 + 7);
  }
  if (group_distance) modal_.incremental = std::lround(group_distance->value) == 91;
  if (group_path) {
    if (g64) {
      modal_.blending = true;
      modal_.tolerance = options_.default_blend_tolerance;
      if (p != nullptr) {
        if (p->value < 0.0) {
          error(line_no, p->column, word_text(*p) + ": blending tolerance must be >= 0");
          return false;
        }
        if (p->value > 0.0) modal_.tolerance = p->value * length_factor();
      }
    } else {
      modal_.blending = false;
    }
  }
  if (const GcodeWord* fw = get('F')) {
    const double feed = fw->value * length_factor() / 60.0;  // [m/s]
    if (!(feed > 0.0)) {
      error(line_no, fw->column, word_text(*fw) + ": feed rate must be > 0");
      return false;
    }
    if (feed > cell_.motion.linear_speed * (1.0 + 1e-9)) {
      error(line_no, fw->column, word_text(*fw) + ": feed " + fmt(feed) +
                                     " m/s exceeds the cell's speed limit " +
                                     fmt(cell_.motion.linear_speed) + " m/s");
      return false;
    }
    modal_.feed = feed;
  }
  if (group_io && !output_event(line_no, *group_io, p)) return false;
  if (group_jet && !output_event(line_no, *group_jet, nullptr)) return false;
  if (group_dwell) {
    if (first_axis != nullptr) {
      error(line_no, first_axis->column, word_text(*first_axis) + ": axis words are not allowed with G4");
      return false;
    }
    if (p == nullptr) {
      error(line_no, group_dwell->column, word_text(*group_dwell) + ": missing P word (dwell time in seconds)");
      return false;
    }
    if (p->value < 0.0 || p->value > options_.max_dwell) {
      error(line_no, p->column, word_text(*p) + ": dwell must be in [0, " + fmt(options_.max_dwell) + "] s");
      return false;
    }
    PlanStep st;
    st.kind = StepKind::kDwell;
    st.line = line_no;
    st.dwell = p->value;
    push(st, group_dwell->column, word_text(*group_dwell));
  }
  if (group_g10) {
    if (!set_offsets(line_no, *group_g10, get('L'), p, value)) return false;
  } else if (group_g92) {
    if (!set_g92(line_no, *group_g92, value)) return false;
  }
  if (group_motion) modal_.motion = static_cast<int>(std::lround(group_motion->value));
  const int code = modal_.motion;
  if (group_g53 != nullptr) {
    if (code != 0 && code != 1) {
      error(line_no, group_g53->column, word_text(*group_g53) + ": needs G0 or G1 (motion in cell coordinates)");
      return false;
    }
    if (modal_.incremental) {
      error(line_no, group_g53->column, word_text(*group_g53) + ": not allowed in incremental mode (G91)");
      return false;
    }
    if (first_axis == nullptr) {
      error(line_no, group_g53->column, word_text(*group_g53) + ": missing axis word");
      return false;
    }
  }
  if (first_axis != nullptr && offset_word == nullptr) {
    if (code < 0) {
      error(line_no, first_axis->column, word_text(*first_axis) + ": axis word without motion mode (G0, G1, G2 or G3)");
      return false;
    }
    if (!motion(line_no, code, group_motion, value, first_axis, group_g53 != nullptr)) return false;
  } else {
    if (group_motion && (code == 2 || code == 3)) {
      error(line_no, group_motion->column, word_text(*group_motion) + ": arc without end point (no axis word)");
      return false;
    }
    for (char c : {'I', 'J', 'K', 'R'}) {
      if (c == 'R' && group_g10 != nullptr) continue;
      if (const GcodeWord* w = get(c)) {
        error(line_no, w->column, word_text(*w) + ": unused word (no arc on the line)");
        return false;
      }
    }
  }
  if (group_stop) {
    const int stop = static_cast<int>(std::lround(group_stop->value));
    PlanStep st;
    st.kind = StepKind::kEvent;
    st.line = line_no;
    st.event = stop == 0 ? EventKind::kPause : EventKind::kProgramEnd;
    push(st, group_stop->column, word_text(*group_stop));
    if (stop != 0) modal_.ended = true;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Program structure and execution of the O-words.

struct ProgramLine {
  std::string_view text;
  int oword = -1;  // index into Structure::owords, -1 for a plain line
};

struct OwordInfo {
  OwordKind kind = OwordKind::kNone;
  std::string label;
  int line = 0;        // program line index (0-based)
  int column = 1;
  int next = -1;       // if/elseif: the next branch (elseif, else, endif); do: its closing while
  int end = -1;        // the block's last line: endsub, endif, endwhile, closing while, endrepeat
  int head = -1;       // endwhile / closing while / endrepeat / break / continue / return: block head line
};

struct Structure {
  std::vector<ProgramLine> lines;
  std::vector<OwordInfo> owords;
  std::map<std::string, int, std::less<>> subs;  // label -> line index of "sub"
  bool truncated = false;                         // more than max_lines lines
};

bool is_loop(OwordKind k) { return k == OwordKind::kWhile || k == OwordKind::kDo || k == OwordKind::kRepeat; }

// Splits the text into lines and matches the O-word blocks. Errors go to `report`.
template <typename Report>
void scan_structure(std::string_view text, const GcodeOptions& options, Structure& s, Report&& report) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    if (static_cast<int>(s.lines.size()) >= options.max_lines) {
      s.truncated = true;
      break;
    }
    s.lines.push_back({text.substr(pos, end - pos), -1});
    pos = end + 1;
  }
  GcodeLine line;
  TokenizeError err;
  std::vector<int> open;  // owords indices of the open blocks
  for (std::size_t i = 0; i < s.lines.size(); ++i) {
    ProgramLine& pl = s.lines[i];
    if (pl.text.size() > options.max_line_length || !starts_with_oword(pl.text)) continue;
    const int line_no = static_cast<int>(i) + 1;
    if (read_gcode_line(pl.text, nullptr, line, err) != TokenizeStatus::kOk) {
      report(line_no, err.column, err.message);
      continue;
    }
    if (line.oword.kind == OwordKind::kNone) continue;
    OwordInfo info;
    info.kind = line.oword.kind;
    info.label = line.oword.label;
    info.line = static_cast<int>(i);
    info.column = line.oword.column;
    const int index = static_cast<int>(s.owords.size());
    pl.oword = index;
    const std::string what = info.label + " " + to_string(info.kind);
    auto top = [&]() -> OwordInfo* { return open.empty() ? nullptr : &s.owords[static_cast<std::size_t>(open.back())]; };
    auto mismatch = [&](const char* opener) {
      const OwordInfo* t = top();
      report(line_no, info.column,
             what + " without " + info.label + " " + opener +
                 (t != nullptr ? " (the open block is " + t->label + " " + to_string(t->kind) + " at line " +
                                     std::to_string(t->line + 1) + ")"
                               : std::string()));
    };
    auto push_open = [&]() {
      if (static_cast<int>(open.size()) >= options.max_nesting) {
        report(line_no, info.column, what + ": blocks nested deeper than " + std::to_string(options.max_nesting));
        return;
      }
      open.push_back(index);
    };
    s.owords.push_back(info);
    OwordInfo& me = s.owords.back();
    switch (info.kind) {
      case OwordKind::kSub:
        if (!open.empty()) {
          const OwordInfo* t = top();
          report(line_no, info.column, what + ": a subroutine must not be defined inside " + t->label + " " +
                                           to_string(t->kind) + " (line " + std::to_string(t->line + 1) + ")");
          break;
        }
        if (!s.subs.emplace(info.label, static_cast<int>(i)).second) {
          report(line_no, info.column, what + ": " + info.label + " is defined twice (first at line " +
                                           std::to_string(s.owords[static_cast<std::size_t>(s.lines[static_cast<std::size_t>(s.subs.find(info.label)->second)].oword)].line + 1) + ")");
          break;
        }
        push_open();
        break;
      case OwordKind::kEndsub: {
        OwordInfo* t = top();
        if (t == nullptr || t->kind != OwordKind::kSub || t->label != info.label) {
          mismatch("sub");
          break;
        }
        t->end = static_cast<int>(i);
        me.head = t->line;
        open.pop_back();
        break;
      }
      case OwordKind::kIf: case OwordKind::kDo: case OwordKind::kRepeat:
        push_open();
        break;
      case OwordKind::kWhile: {
        OwordInfo* t = top();
        if (t != nullptr && t->kind == OwordKind::kDo && t->label == info.label) {
          t->next = static_cast<int>(i);
          t->end = static_cast<int>(i);
          me.head = t->line;
          me.end = static_cast<int>(i);
          open.pop_back();
        } else {
          push_open();
        }
        break;
      }
      case OwordKind::kElseif: case OwordKind::kElse: case OwordKind::kEndif: {
        OwordInfo* t = top();
        if (t == nullptr || t->kind != OwordKind::kIf || t->label != info.label) {
          mismatch("if");
          break;
        }
        // Walk the branch chain to its last element.
        OwordInfo* last = t;
        while (last->next >= 0) last = &s.owords[static_cast<std::size_t>(s.lines[static_cast<std::size_t>(last->next)].oword)];
        if (last->kind == OwordKind::kElse && info.kind != OwordKind::kEndif) {
          report(line_no, info.column, what + " after " + info.label + " else (line " + std::to_string(last->line + 1) + ")");
          break;
        }
        last->next = static_cast<int>(i);
        me.head = t->line;
        if (info.kind == OwordKind::kEndif) {
          // Every branch learns the endif.
          for (OwordInfo* b = t; b != &me; b = &s.owords[static_cast<std::size_t>(s.lines[static_cast<std::size_t>(b->next)].oword)]) {
            b->end = static_cast<int>(i);
          }
          me.end = static_cast<int>(i);
          open.pop_back();
        }
        break;
      }
      case OwordKind::kEndwhile: case OwordKind::kEndrepeat: {
        const OwordKind opener = info.kind == OwordKind::kEndwhile ? OwordKind::kWhile : OwordKind::kRepeat;
        OwordInfo* t = top();
        if (t == nullptr || t->kind != opener || t->label != info.label) {
          mismatch(to_string(opener));
          break;
        }
        t->end = static_cast<int>(i);
        me.head = t->line;
        open.pop_back();
        break;
      }
      case OwordKind::kBreak: case OwordKind::kContinue: case OwordKind::kReturn: {
        bool found = false;
        for (auto it = open.rbegin(); it != open.rend(); ++it) {
          const OwordInfo& b = s.owords[static_cast<std::size_t>(*it)];
          const bool match = info.kind == OwordKind::kReturn ? b.kind == OwordKind::kSub : is_loop(b.kind);
          if (match && b.label == info.label) {
            me.head = b.line;
            found = true;
            break;
          }
          if (b.kind == OwordKind::kSub) break;
        }
        if (!found) {
          report(line_no, info.column,
                 what + (info.kind == OwordKind::kReturn ? ": not inside subroutine " + info.label
                                                         : ": not inside a loop " + info.label));
        }
        break;
      }
      case OwordKind::kCall: case OwordKind::kNone:
        break;
    }
  }
  for (int index : open) {
    const OwordInfo& b = s.owords[static_cast<std::size_t>(index)];
    const char* closer = b.kind == OwordKind::kSub ? "endsub" : b.kind == OwordKind::kIf ? "endif"
                         : b.kind == OwordKind::kWhile ? "endwhile" : b.kind == OwordKind::kDo ? "while" : "endrepeat";
    report(b.line + 1, b.column, b.label + " " + to_string(b.kind) + ": no matching " + b.label + " " + closer);
  }
}

struct CallFrame {
  std::string label;
  int call_line = 0;                 // 1-based line of the call
  int return_to = 0;                 // line index after the call
  std::array<double, 30> saved{};    // #1..#30 of the caller
  std::size_t loop_depth = 0;        // loops open in the caller
};

struct LoopState {
  int head = 0;               // line index of while / do / repeat
  std::size_t call_depth = 0;
  long passes = 0;            // passes started
  long remaining = 0;         // repeat: passes still to run
};

}  // namespace

const char* work_offset_code(int system) {
  static constexpr const char* kCodes[] = {"G53", "G54", "G55", "G56", "G57", "G58", "G59", "G59.1", "G59.2", "G59.3"};
  return system >= 0 && system <= 9 ? kCodes[system] : "?";
}

std::vector<GcodeError> interpret_gcode(std::string_view text, std::string_view name,
                                        const CellModel& cell, const Pose& start, double start_tool,
                                        const GcodeOptions& options, GcodeProgram& program) {
  std::vector<GcodeError> errors;
  program = GcodeProgram{};
  program.name = std::string(name);
  Interpreter interp(name, cell, start, start_tool, options, program, errors);
  Structure s;
  scan_structure(text, options, s, [&](int line, int column, std::string message) {
    if (static_cast<int>(errors.size()) < options.max_errors) interp.error(line, column, std::move(message));
  });
  if (!errors.empty()) {
    program.line_count = static_cast<int>(s.lines.size());
    return errors;
  }
  GcodeLine line;
  TokenizeError token_error;
  std::vector<CallFrame> calls;
  std::vector<LoopState> loops;
  const int n = static_cast<int>(s.lines.size());
  int pc = 0;
  int max_line = 0;
  long executed = 0;
  bool branch_jump = false;  // arrived at an elseif / else from a false condition
  bool stopped = false;      // control-flow error: execution ends
  auto context = [&]() {
    // The innermost three calls, then how many more.
    std::string c;
    std::size_t listed = 0;
    for (auto it = calls.rbegin(); it != calls.rend() && listed < 3; ++it, ++listed) {
      c += (c.empty() ? " (in " : ", in ") + it->label + " called from line " + std::to_string(it->call_line);
    }
    if (calls.size() > listed) c += ", and " + std::to_string(calls.size() - listed) + " more calls";
    return c.empty() ? c : c + ")";
  };
  auto fail = [&](int index, int column, std::string message) {
    interp.error(index + 1, column, std::move(message));
    stopped = true;
  };
  auto read_oword = [&](int index) -> bool {
    if (read_gcode_line(s.lines[static_cast<std::size_t>(index)].text, &interp, line, token_error) != TokenizeStatus::kOk) {
      fail(index, token_error.column, token_error.message);
      return false;
    }
    return true;
  };
  auto info_at = [&](int index) -> const OwordInfo& {
    return s.owords[static_cast<std::size_t>(s.lines[static_cast<std::size_t>(index)].oword)];
  };
  // A new pass of the innermost loop (its head `info`): counts it and refuses past the bound.
  auto count_pass = [&](const OwordInfo& info) -> bool {
    if (++loops.back().passes > options.max_loop_iterations) {
      fail(info.line, info.column, info.label + " " + to_string(info.kind) + ": more than " +
                                       std::to_string(options.max_loop_iterations) +
                                       " iterations (a loop that does not end?)");
      return false;
    }
    return true;
  };
  while (pc < n && !interp.ended() && !stopped) {
    if (++executed > options.max_executed_lines) {
      const int at = loops.empty() ? pc : loops.back().head;
      const OwordInfo* info = loops.empty() ? nullptr : &info_at(at);
      fail(at, info ? info->column : 1,
           (info ? info->label + " " + to_string(info->kind) + ": " : std::string()) + "the program runs more than " +
               std::to_string(options.max_executed_lines) + " lines (a loop that does not end?)");
      break;
    }
    if (interp.step_count() > options.max_steps) {
      fail(pc, 1, "the program produces more than " + std::to_string(options.max_steps) + " steps");
      break;
    }
    max_line = std::max(max_line, pc + 1);
    const ProgramLine& pl = s.lines[static_cast<std::size_t>(pc)];
    const int line_no = pc + 1;
    if (pl.oword < 0) {
      branch_jump = false;
      if (pl.text.size() > options.max_line_length) {
        interp.error(line_no, static_cast<int>(options.max_line_length) + 1,
                     "line longer than " + std::to_string(options.max_line_length) + " characters");
      } else if (read_gcode_line(pl.text, &interp, line, token_error) != TokenizeStatus::kOk) {
        interp.error(line_no, token_error.column, token_error.message);
      } else {
        for (const GcodeAssignment& a : line.assignments) {
          if (a.index > 0) {
            interp.parameters().set(a.index, a.value);
          } else {
            interp.parameters().set_named(a.name, a.value);
          }
        }
        if (!line.words.empty()) (void)interp.line(line_no, line.words);
      }
      if (static_cast<int>(errors.size()) >= options.max_errors) break;
      ++pc;
      continue;
    }
    const OwordInfo& info = info_at(pc);
    const bool from_branch = branch_jump;
    branch_jump = false;
    const std::string what = info.label + " " + to_string(info.kind);
    switch (info.kind) {
      case OwordKind::kSub:
        pc = info.end + 1;  // definitions are skipped where they stand
        break;
      case OwordKind::kEndsub: case OwordKind::kReturn: {
        if (calls.empty()) {  // cannot happen: the structure scan puts them inside a sub
          fail(pc, info.column, what + ": not inside a called subroutine");
          break;
        }
        if (!read_oword(pc)) break;
        interp.parameters().set_named("_value", line.oword.has_value ? line.oword.value : 0.0);
        interp.parameters().set_named("_value_returned", line.oword.has_value ? 1.0 : 0.0);
        CallFrame& f = calls.back();
        for (int k = 0; k < 30; ++k) interp.parameters().set(k + 1, f.saved[static_cast<std::size_t>(k)]);
        interp.parameters().pop_scope();
        loops.resize(f.loop_depth);
        pc = f.return_to;
        calls.pop_back();
        interp.set_context(context());
        break;
      }
      case OwordKind::kCall: {
        if (!read_oword(pc)) break;
        const auto it = s.subs.find(info.label);
        if (it == s.subs.end()) {
          fail(pc, info.column, what + ": no subroutine " + info.label +
                                    " in the program (subroutine files are not supported)");
          break;
        }
        if (static_cast<int>(calls.size()) >= options.max_call_depth) {
          fail(pc, info.column, what + ": calls nested deeper than " + std::to_string(options.max_call_depth) +
                                    " (a recursion that does not end?)");
          break;
        }
        CallFrame f;
        f.label = info.label;
        f.call_line = line_no;
        f.return_to = pc + 1;
        f.loop_depth = loops.size();
        for (int k = 0; k < 30; ++k) {
          f.saved[static_cast<std::size_t>(k)] = interp.parameters().get(k + 1);
          const auto& args = line.oword.arguments;
          interp.parameters().set(k + 1, k < static_cast<int>(args.size()) ? args[static_cast<std::size_t>(k)] : 0.0);
        }
        interp.parameters().push_scope();
        calls.push_back(std::move(f));
        interp.set_context(context());
        pc = it->second + 1;
        break;
      }
      case OwordKind::kIf: case OwordKind::kElseif: {
        if (info.kind == OwordKind::kElseif && !from_branch) {
          pc = info.end;  // the previous branch ran: to the endif
          break;
        }
        if (!read_oword(pc)) break;
        if (line.oword.value != 0.0) {
          ++pc;
        } else {
          pc = info.next;
          branch_jump = true;
        }
        break;
      }
      case OwordKind::kElse:
        pc = from_branch ? pc + 1 : info.end;
        break;
      case OwordKind::kEndif:
        ++pc;
        break;
      case OwordKind::kWhile: {
        if (info.head >= 0) {  // the end of a do-while
          if (!read_oword(pc)) break;
          if (line.oword.value != 0.0) {
            if (!count_pass(info_at(info.head))) break;
            pc = info.head + 1;
          } else {
            loops.pop_back();
            ++pc;
          }
          break;
        }
        if (loops.empty() || loops.back().head != pc || loops.back().call_depth != calls.size()) {
          loops.push_back({pc, calls.size(), 0, 0});
        }
        if (!read_oword(pc)) break;
        if (line.oword.value != 0.0) {
          if (!count_pass(info)) break;
          ++pc;
        } else {
          loops.pop_back();
          pc = info.end + 1;
        }
        break;
      }
      case OwordKind::kEndwhile:
        pc = info.head;
        break;
      case OwordKind::kDo:
        loops.push_back({pc, calls.size(), 1, 0});
        ++pc;
        break;
      case OwordKind::kRepeat: {
        if (!read_oword(pc)) break;
        const double v = line.oword.value;
        const double r = std::round(v);
        if (!(std::abs(v - r) <= 1e-4) || r < 0.0) {
          fail(pc, info.column, what + ": count " + fmt(v) + " is not a non-negative integer");
          break;
        }
        if (r > static_cast<double>(options.max_loop_iterations)) {
          fail(pc, info.column, what + ": " + fmt(r, 12) + " iterations exceed the limit of " +
                                    std::to_string(options.max_loop_iterations));
          break;
        }
        if (r == 0.0) {
          pc = info.end + 1;
          break;
        }
        loops.push_back({pc, calls.size(), 1, static_cast<long>(r)});
        ++pc;
        break;
      }
      case OwordKind::kEndrepeat: {
        LoopState& l = loops.back();
        if (--l.remaining > 0) {
          if (!count_pass(info_at(info.head))) break;
          pc = info.head + 1;
        } else {
          loops.pop_back();
          ++pc;
        }
        break;
      }
      case OwordKind::kBreak: case OwordKind::kContinue: {
        while (!loops.empty() && loops.back().head != info.head) loops.pop_back();
        const OwordInfo& loop = info_at(info.head);
        if (info.kind == OwordKind::kBreak) {
          if (!loops.empty()) loops.pop_back();
          pc = loop.end + 1;
        } else {
          // while: back to its test (a new pass); do / repeat: to their closing line.
          pc = loop.kind == OwordKind::kWhile ? loop.line : loop.end;
        }
        break;
      }
      case OwordKind::kNone:
        ++pc;
        break;
    }
    if (static_cast<int>(errors.size()) >= options.max_errors) break;
  }
  if (!stopped && !interp.ended() && s.truncated && static_cast<int>(errors.size()) < options.max_errors) {
    interp.set_context("");
    interp.error(options.max_lines + 1, 1, "program longer than " + std::to_string(options.max_lines) + " lines");
    max_line = options.max_lines + 1;
  }
  const int line_no = max_line;
  program.line_count = line_no;
  if (errors.empty()) {
    bool any = false;
    for (const PlanStep& st : program.steps) {
      if (st.kind != StepKind::kEvent || st.event != EventKind::kProgramEnd) any = true;
    }
    if (!any) {
      errors.push_back({std::string(name), 1, 1, "empty program: no motion, dwell or output"});
    } else if (!interp.ended()) {
      PlanStep st;  // implicit end of program
      st.kind = StepKind::kEvent;
      st.line = line_no;
      st.event = EventKind::kProgramEnd;
      program.steps.push_back(st);
      program.sources.push_back({line_no, 1, "end of file"});
    }
  }
  return errors;
}

}  // namespace cdpr
