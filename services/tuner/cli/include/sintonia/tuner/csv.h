#pragma once
// Minimal numeric CSV reader: first line is the header (column names), then one sample per line.
// "nan"/"inf" parse as such (the VRFT validation then names the field); anything else that is not a
// number is an error naming file, line and column.
#include <cstddef>
#include <istream>
#include <string>
#include <vector>

#include "sintonia/vrft/limits.h"

namespace sintonia::tuner {

struct CsvTable {
  std::string source;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[j][k]
  /// Column by name; throws std::invalid_argument "<source> has no column '<name>' (columns: ...)".
  const std::vector<double>& column(const std::string& name) const;
  bool has(const std::string& name) const;
};

/// Throws std::invalid_argument naming the file, the line and the column on malformed input, and
/// on more than max_rows rows or vrft::kMaxCsvColumns columns (read a line at a time: it stops
/// at the first row beyond max_rows).
CsvTable read_csv(const std::string& path, std::size_t max_rows = vrft::kMaxDatasetSamples);
CsvTable parse_csv(std::istream& in, const std::string& source, std::size_t max_rows = vrft::kMaxDatasetSamples);
CsvTable parse_csv(const std::string& text, const std::string& source,
                   std::size_t max_rows = vrft::kMaxDatasetSamples);

}  // namespace sintonia::tuner
