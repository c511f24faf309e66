#pragma once
// Field conversions between sintonia::wire structs and fastddsgen's classes. The generated lists
// (fast_decls.inc / fast_fields.inc) call convert() on every member; each field kind is handled here.
#include <string>
#include <type_traits>
#include <vector>

#include "sintonia.h"
#include "sintonia/wire/types.h"

namespace sintonia::transport::fast_convert {

#include "sintonia/wire/fast_decls.inc"

template <class T>
  requires std::is_arithmetic_v<T>
void convert(const T& from, T& to) { to = from; }

inline void convert(const std::string& from, std::string& to) { to = from; }

template <class From, class To>
  requires(std::is_enum_v<From> && std::is_enum_v<To>)
void convert(const From& from, To& to) { to = static_cast<To>(static_cast<std::underlying_type_t<From>>(from)); }

template <class From, class To>
void convert(const std::vector<From>& from, std::vector<To>& to) {
  if constexpr (std::is_same_v<From, To> && !std::is_enum_v<From>) {
    to = from;
  } else {
    to.resize(from.size());
    for (std::size_t i = 0; i < from.size(); ++i) convert(from[i], to[i]);
  }
}

#include "sintonia/wire/fast_fields.inc"

}  // namespace sintonia::transport::fast_convert
