#pragma once
// Minimal numeric CSV reader: first line is the header (column names), then one sample per line.
// "nan"/"inf" parse as such (the VRFT validation then names the field); anything else that is not a
// number is an error naming file, line and column.
#include <string>
#include <vector>

namespace sintonia::tuner {

struct CsvTable {
  std::string source;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[j][k]
  /// Column by name; throws std::invalid_argument "<source> has no column '<name>' (columns: ...)".
  const std::vector<double>& column(const std::string& name) const;
  bool has(const std::string& name) const;
};

/// Throws std::invalid_argument naming the file, the line and the column on malformed input.
CsvTable read_csv(const std::string& path);
CsvTable parse_csv(const std::string& text, const std::string& source);

}  // namespace sintonia::tuner
