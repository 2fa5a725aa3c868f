#pragma once
// Qos: value type over a Cyclone dds_qos_t with a fluent builder and typed getters.
//
//   Qos q = Qos{}.reliable().keep_last(1).deadline(10ms).transient_local();
//
// Durations are std::chrono::nanoseconds; kInfinite (= nanoseconds::max()) is DDS_INFINITY.
// Getters return std::nullopt when the policy is not set in this Qos.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct dds_qos;  // Cyclone's dds_qos_t, opaque here

namespace cdpr::runtime::dds {

inline constexpr std::chrono::nanoseconds kInfinite = std::chrono::nanoseconds::max();

enum class Reliability : std::uint8_t { best_effort, reliable };
enum class Durability : std::uint8_t { volatile_, transient_local };
enum class HistoryKind : std::uint8_t { keep_last, keep_all };
enum class LivelinessKind : std::uint8_t { automatic, manual_by_participant, manual_by_topic };

struct History {
  HistoryKind kind{HistoryKind::keep_last};
  std::int32_t depth{1};  // samples per instance (keep_last only)
  friend bool operator==(const History&, const History&) = default;
};

struct Liveliness {
  LivelinessKind kind{LivelinessKind::automatic};
  std::chrono::nanoseconds lease{kInfinite};
  friend bool operator==(const Liveliness&, const Liveliness&) = default;
};

class Qos {
 public:
  Qos();
  ~Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;

  // Reliable delivery; a writer blocks at most `max_blocking_time` when resources are full.
  Qos& reliable(std::chrono::nanoseconds max_blocking_time = std::chrono::milliseconds(100));
  Qos& best_effort();
  Qos& volatile_durability();
  Qos& transient_local();
  Qos& keep_last(std::int32_t depth);
  Qos& keep_all();
  // Maximum period between samples of an instance; a miss raises the deadline-missed status.
  Qos& deadline(std::chrono::nanoseconds period);
  Qos& liveliness(LivelinessKind kind, std::chrono::nanoseconds lease);
  // Samples older than `duration` (since their source time stamp) are dropped.
  Qos& lifespan(std::chrono::nanoseconds duration);
  // Publisher / subscriber partitions (replaces any previous list).
  Qos& partition(std::string_view name);
  Qos& partitions(const std::vector<std::string>& names);
  // Entity name shown by DDS tools.
  Qos& entity_name(std::string_view name);
  // Copies every policy set in `other` over this one.
  Qos& merge(const Qos& other);

  [[nodiscard]] std::optional<Reliability> reliability() const;
  [[nodiscard]] std::optional<std::chrono::nanoseconds> max_blocking_time() const;
  [[nodiscard]] std::optional<Durability> durability() const;
  [[nodiscard]] std::optional<History> history() const;
  [[nodiscard]] std::optional<std::chrono::nanoseconds> deadline() const;
  [[nodiscard]] std::optional<Liveliness> liveliness() const;
  [[nodiscard]] std::optional<std::chrono::nanoseconds> lifespan() const;
  [[nodiscard]] std::vector<std::string> partitions() const;

  // The underlying dds_qos_t (for the .cpp files of the DDS layer).
  [[nodiscard]] const dds_qos* native() const noexcept { return qos_; }
  [[nodiscard]] dds_qos* native() noexcept { return qos_; }
  // Takes ownership of a dds_qos_t (e.g. from dds_get_qos).
  [[nodiscard]] static Qos adopt(dds_qos* qos) noexcept;

 private:
  explicit Qos(dds_qos* qos) noexcept : qos_(qos) {}
  dds_qos* qos_;
};

}  // namespace cdpr::runtime::dds
