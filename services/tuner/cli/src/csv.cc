#include "sintonia/tuner/csv.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sintonia/text/text.h"

namespace sintonia::tuner {
namespace {
using text::trim;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}
}  // namespace

const std::vector<double>& CsvTable::column(const std::string& name) const {
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return columns[j];
  std::string all;
  for (const auto& n : names) all += (all.empty() ? "" : ",") + n;
  throw std::invalid_argument(source + " has no column '" + name + "' (columns: " + all + ")");
}

bool CsvTable::has(const std::string& name) const {
  for (const auto& n : names)
    if (n == name) return true;
  return false;
}

CsvTable parse_csv(std::istream& in, const std::string& source, std::size_t max_rows) {
  CsvTable t;
  t.source = source;
  std::size_t rows = 0;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    if (t.names.empty()) {
      t.names = split(tl);
      if (t.names.size() > vrft::kMaxCsvColumns)
        throw std::invalid_argument(source + ":" + std::to_string(lineno) + ": " + std::to_string(t.names.size()) +
                                    " columns, at most " + std::to_string(vrft::kMaxCsvColumns));
      for (std::size_t i = 0; i < t.names.size(); ++i) {
        const std::string at = source + ":" + std::to_string(lineno) + ": ";
        if (t.names[i].empty()) throw std::invalid_argument(at + "empty column name in header");
        // Which of two columns of one name a spec means cannot be told: refuse rather than guess.
        for (std::size_t j = 0; j < i; ++j)
          if (t.names[j] == t.names[i])
            throw std::invalid_argument(at + "column '" + t.names[i] + "' appears twice in the header (columns " +
                                        std::to_string(j + 1) + " and " + std::to_string(i + 1) + ")");
      }
      t.columns.assign(t.names.size(), {});
      continue;
    }
    if (++rows > max_rows)
      throw std::invalid_argument(source + ":" + std::to_string(lineno) + ": more than " + std::to_string(max_rows) +
                                  " rows: a design reads at most " + std::to_string(vrft::kMaxDatasetSamples) +
                                  " rows of its --data files together (and of its --iv-data files)");
    const auto cells = split(tl);
    if (cells.size() != t.names.size())
      throw std::invalid_argument(source + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                                  " fields, the header has " + std::to_string(t.names.size()));
    for (std::size_t j = 0; j < cells.size(); ++j) {
      const char* b = cells[j].c_str();
      char* end = nullptr;
      const double v = std::strtod(b, &end);
      if (cells[j].empty() || *end != '\0')
        throw std::invalid_argument(source + ":" + std::to_string(lineno) + ": column '" + t.names[j] + "': '" +
                                    cells[j] + "' is not a number");
      t.columns[j].push_back(v);
    }
  }
  if (t.names.empty()) throw std::invalid_argument(source + ": empty file (no header)");
  return t;
}

CsvTable parse_csv(const std::string& text, const std::string& source, std::size_t max_rows) {
  std::istringstream in(text);
  return parse_csv(in, source, max_rows);
}

CsvTable read_csv(const std::string& path, std::size_t max_rows) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("cannot open data file '" + path + "'");
  return parse_csv(f, path, max_rows);
}

}  // namespace sintonia::tuner
