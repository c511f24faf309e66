#pragma once
// Field conversions between sintonia::wire structs and idlc's C structs. The generated lists
// (cyclone_decls.inc / cyclone_fields.inc) call convert() on every member; each field kind is handled
// here. Strings and sequence buffers written to the vendor side are dds_alloc'ed: free them with
// dds_sample_free(sample, desc, DDS_FREE_CONTENTS).
#include <dds/dds.h>

#include <string>
#include <type_traits>
#include <vector>

#include "sintonia.h"
#include "sintonia/wire/types.h"

namespace sintonia::transport::cyclone_convert {

#include "sintonia/wire/cyclone_decls.inc"

template <class T>
  requires std::is_arithmetic_v<T>
void convert(const T& from, T& to) { to = from; }

inline void convert(const std::string& from, char*& to) { to = dds_string_dup(from.c_str()); }
inline void convert(const char* from, std::string& to) { to = from != nullptr ? from : ""; }

template <class From, class To>
  requires(std::is_enum_v<From> && std::is_enum_v<To>)
void convert(const From& from, To& to) { to = static_cast<To>(static_cast<std::underlying_type_t<From>>(from)); }

template <class Seq>
concept CycloneSequence = requires(Seq s) {
  s._buffer;
  s._length;
  s._maximum;
  s._release;
};

template <class T, CycloneSequence Seq>
void convert(const std::vector<T>& from, Seq& to) {
  using Elem = std::remove_pointer_t<decltype(to._buffer)>;
  const auto n = static_cast<uint32_t>(from.size());
  to._length = to._maximum = n;
  to._release = true;
  to._buffer = n == 0 ? nullptr : static_cast<Elem*>(dds_alloc(n * sizeof(Elem)));  // zero-filled
  for (uint32_t i = 0; i < n; ++i) convert(from[i], to._buffer[i]);
}

template <CycloneSequence Seq, class T>
void convert(const Seq& from, std::vector<T>& to) {
  to.resize(from._length);
  for (uint32_t i = 0; i < from._length; ++i) convert(from._buffer[i], to[i]);
}

#include "sintonia/wire/cyclone_fields.inc"

}  // namespace sintonia::transport::cyclone_convert
