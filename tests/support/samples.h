#pragma once
// Deterministic samples of every wire type, and a field-by-field comparison that names the first
// field that differs. Used by the round-trip and interop tests.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "sintonia/wire/types.h"

namespace sintonia::testing {

// kEmpty: zeros, empty strings and sequences. kLarge: 10,000-element sequences, 10,000-character
// strings, extreme numbers. kMixed: short sequences, UTF-8 strings, ordinary numbers.
enum class Variant { kEmpty, kLarge, kMixed };
inline constexpr Variant kVariants[] = {Variant::kEmpty, Variant::kLarge, Variant::kMixed};
inline const char* variant_name(Variant v) {
  return v == Variant::kEmpty ? "empty" : v == Variant::kLarge ? "large" : "mixed";
}
inline constexpr std::size_t kLargeCount = 10000;

template <class T> struct IsVector : std::false_type {};
template <class T> struct IsVector<std::vector<T>> : std::true_type {};

class Filler {
 public:
  // Strings named in `short_fields` (the keys) stay short: keys are limited to 255 bytes.
  Filler(Variant v, int salt, bool in_sequence = false, std::vector<std::string_view> short_fields = {})
      : v_(v), n_(salt * 7919), in_seq_(in_sequence), short_fields_(std::move(short_fields)) {}

  template <class T>
  void operator()(const char* name, T& field) {
    const bool keep_short = std::find(short_fields_.begin(), short_fields_.end(), name) != short_fields_.end();
    const bool was = in_seq_;
    in_seq_ = in_seq_ || keep_short;
    fill(field);
    in_seq_ = was;
  }

  template <class T>
  void fill(T& x) {
    ++n_;
    if constexpr (std::is_same_v<T, bool>) {
      x = v_ != Variant::kEmpty && (n_ % 2 == 1 || v_ == Variant::kLarge);
    } else if constexpr (std::is_enum_v<T>) {
      const auto& names = wire::EnumInfo<T>::kNames;
      const std::size_t i = v_ == Variant::kEmpty ? 0 : v_ == Variant::kLarge ? names.size() - 1 : n_ % names.size();
      x = static_cast<T>(i);
    } else if constexpr (std::is_floating_point_v<T>) {
      if (v_ == Variant::kEmpty) x = 0;
      else if (v_ == Variant::kLarge) x = (n_ % 3 == 0) ? std::numeric_limits<T>::max() : (n_ % 3 == 1) ? std::numeric_limits<T>::denorm_min() : -static_cast<T>(n_) / 3;
      else x = static_cast<T>(n_) / 7 - 100;
    } else if constexpr (std::is_integral_v<T>) {
      if (v_ == Variant::kEmpty) x = 0;
      else if (v_ == Variant::kLarge) x = (n_ % 2 == 0) ? std::numeric_limits<T>::max() : std::numeric_limits<T>::min();
      else x = static_cast<T>(n_ % 100 + 1);
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (v_ == Variant::kEmpty) x.clear();
      else if (v_ == Variant::kLarge && !in_seq_) x = long_string();
      else x = "s" + std::to_string(n_) + (v_ == Variant::kMixed ? " ação µs ✓" : "");
    } else if constexpr (IsVector<T>::value) {
      const std::size_t count = v_ == Variant::kEmpty ? 0 : v_ == Variant::kLarge ? kLargeCount : 3;
      x.resize(count);
      Filler inner(v_, n_, true);
      for (auto& e : x) inner.fill(e);
    } else {
      wire::visit_fields(x, *this);  // a nested struct
    }
  }

 private:
  std::string long_string() const {
    std::string s(kLargeCount, 'a');
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = static_cast<char>('a' + (i * 31 + n_) % 26);
    return s;
  }
  Variant v_;
  long n_;
  bool in_seq_;  // strings inside sequences (and keys) are short
  std::vector<std::string_view> short_fields_;
};

template <class T>
T make_sample(Variant v, int salt) {
  T sample;
  const auto& keys = wire::TypeInfo<T>::kKeyFields;
  Filler f(v, salt, false, std::vector<std::string_view>(keys.begin(), keys.end()));
  wire::visit_fields(sample, f);
  return sample;
}

// Describes the first difference between two samples, or nullopt when they are equal field by field.
template <class T>
std::optional<std::string> first_difference(const T& expected, const T& actual, const std::string& path = "") {
  if constexpr (IsVector<T>::value) {
    if (expected.size() != actual.size()) {
      return path + ": length " + std::to_string(actual.size()) + ", expected " + std::to_string(expected.size());
    }
    for (std::size_t i = 0; i < expected.size(); ++i) {
      if (auto d = first_difference(expected[i], actual[i], path + "[" + std::to_string(i) + "]")) return d;
    }
    return std::nullopt;
  } else if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T> || std::is_same_v<T, std::string>) {
    if (expected == actual) return std::nullopt;
    if constexpr (std::is_same_v<T, std::string>) {
      return path + ": string of " + std::to_string(actual.size()) + " bytes differs from the expected " +
             std::to_string(expected.size()) + " bytes";
    } else {
      std::ostringstream s;
      s.precision(17);
      s << path << ": " << +static_cast<std::conditional_t<std::is_enum_v<T>, int, T>>(actual) << ", expected "
        << +static_cast<std::conditional_t<std::is_enum_v<T>, int, T>>(expected);
      return s.str();
    }
  } else {
    std::optional<std::string> found;
    // Walk both structs in step: visit the expected one, index into the actual one by position.
    std::vector<const void*> actual_fields;
    wire::visit_fields(actual, [&](const char*, const auto& f) { actual_fields.push_back(&f); });
    std::size_t i = 0;
    wire::visit_fields(expected, [&](const char* name, const auto& f) {
      using F = std::remove_cvref_t<decltype(f)>;
      const auto& a = *static_cast<const F*>(actual_fields[i++]);
      if (!found) found = first_difference(f, a, path.empty() ? std::string(name) : path + "." + name);
    });
    return found;
  }
}

}  // namespace sintonia::testing
