#include "cdpr/trajectory/gcode_interpreter.hpp"

// GCC 12 reports a false -Wrestrict inside std::string concatenation at -O3 (GCC bug 105329).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include <algorithm>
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
};

class Interpreter {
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
  }

  [[nodiscard]] bool ended() const { return modal_.ended; }

  void error(int line, int column, std::string message) {
    errors_.push_back({std::string(name_), line, column, std::move(message)});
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
  bool motion(int line_no, int motion_code, const GcodeWord* motion_word,
              const std::optional<GcodeWord> (&value)[26], const GcodeWord* first_axis);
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
};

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
                         const std::optional<GcodeWord> (&value)[26], const GcodeWord* first_axis) {
  const GcodeWord& named = motion_word != nullptr ? *motion_word : *first_axis;
  const std::string gname = motion_word != nullptr ? word_text(*motion_word) : "G" + std::to_string(code);
  const double f = length_factor();
  auto get = [&](char c) -> const GcodeWord* {
    const auto& v = value[letter_index(c)];
    return v ? &*v : nullptr;
  };
  // Targets.
  Vec3 target = modal_.position;
  const char axes[3] = {'X', 'Y', 'Z'};
  const char* axis_names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (const GcodeWord* w = get(axes[k])) {
      target(k) = (modal_.incremental ? modal_.position(k) : 0.0) + w->value * f;
      if (!(target(k) >= cell_.workspace.min(k) - 1e-9 && target(k) <= cell_.workspace.max(k) + 1e-9)) {
        error(line_no, w->column,
              word_text(*w) + ": target " + axis_names[k] + " = " + fmt(target(k)) +
                  " m is outside the workspace [" + fmt(cell_.workspace.min(k)) + ", " +
                  fmt(cell_.workspace.max(k)) + "] m");
        return false;
      }
    }
  }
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
    const Vec3 start = modal_.position;
    Vec3 chord = target - start;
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
    Vec3 r1 = target - center;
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
    st.segment = make_arc(start, target, center, normal, sweep, R0, R1, modal_.tool, tool, scale_,
                          line_no);
  }
  modal_.position = target;
  modal_.angles_deg = angles;
  modal_.tool = tool;
  push(st, named.column, motion_word != nullptr ? word_text(*motion_word) : word_text(named));
  return true;
}

bool Interpreter::line(int line_no, const std::vector<GcodeWord>& words) {
  std::optional<GcodeWord> value[26];
  std::vector<const GcodeWord*> g_words;
  std::vector<const GcodeWord*> m_words;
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
      case 'I': case 'J': case 'K': case 'R': case 'P': {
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
  const GcodeWord* group_dwell = nullptr;
  const GcodeWord* group_plane = nullptr;
  const GcodeWord* group_units = nullptr;
  const GcodeWord* group_path = nullptr;
  const GcodeWord* group_distance = nullptr;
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
      case 40: group = &group_dwell; break;
      case 170: case 180: case 190: group = &group_plane; break;
      case 200: case 210: group = &group_units; break;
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
    int p_users = (group_dwell ? 1 : 0) + (group_io ? 1 : 0) + (g64 ? 1 : 0);
    if (p != nullptr && p_users == 0) {
      error(line_no, p->column, word_text(*p) + ": unused word (P goes with G4, G64 or M62-M65)");
      return false;
    }
    if (p_users > 1) {
      const GcodeWord* second = group_io ? group_io : group_path;
      error(line_no, second->column, word_text(*second) + ": P is needed by more than one word on the line");
      return false;
    }
  }
  // Modal settings first (so F and the coordinates use this line's units).
  if (group_plane) modal_.plane = static_cast<int>(std::lround(group_plane->value));
  if (group_units) modal_.inches = std::lround(group_units->value) == 20;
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
  if (group_motion) modal_.motion = static_cast<int>(std::lround(group_motion->value));
  const int code = modal_.motion;
  if (first_axis != nullptr) {
    if (code < 0) {
      error(line_no, first_axis->column, word_text(*first_axis) + ": axis word without motion mode (G0, G1, G2 or G3)");
      return false;
    }
    if (!motion(line_no, code, group_motion, value, first_axis)) return false;
  } else {
    if (group_motion && (code == 2 || code == 3)) {
      error(line_no, group_motion->column, word_text(*group_motion) + ": arc without end point (no axis word)");
      return false;
    }
    for (char c : {'I', 'J', 'K', 'R'}) {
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

}  // namespace

std::vector<GcodeError> interpret_gcode(std::string_view text, std::string_view name,
                                        const CellModel& cell, const Pose& start, double start_tool,
                                        const GcodeOptions& options, GcodeProgram& program) {
  std::vector<GcodeError> errors;
  program = GcodeProgram{};
  program.name = std::string(name);
  Interpreter interp(name, cell, start, start_tool, options, program, errors);
  std::vector<GcodeWord> words;
  TokenizeError token_error;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size() && !interp.ended()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (line_no > options.max_lines) {
      interp.error(line_no, 1, "program longer than " + std::to_string(options.max_lines) + " lines");
      break;
    }
    if (line.size() > options.max_line_length) {
      interp.error(line_no, static_cast<int>(options.max_line_length) + 1,
                   "line longer than " + std::to_string(options.max_line_length) + " characters");
    } else if (tokenize_gcode_line(line, words, token_error) != TokenizeStatus::kOk) {
      interp.error(line_no, token_error.column, token_error.message);
    } else if (!words.empty()) {
      (void)interp.line(line_no, words);
    }
    if (static_cast<int>(errors.size()) >= options.max_errors) break;
  }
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
