#include "sweeps/maps.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <tuple>

#include "engine/output/h5.hpp"
#include "engine/common/number_text.hpp"

namespace gds::sweep {

namespace fs = std::filesystem;

namespace {

struct Acc {
  double s = 0, s2 = 0;
  long long n = 0;
  void add(double v) {
    if (!std::isfinite(v)) return;
    s += v; s2 += v * v; ++n;
  }
  double mean() const { return n ? s / static_cast<double>(n) : NAN; }
  double stddev() const {
    if (n < 2) return n ? 0.0 : NAN;
    const double m = mean();
    return std::sqrt(std::max(0.0, (s2 - static_cast<double>(n) * m * m) / static_cast<double>(n - 1)));
  }
};

}  // namespace

double verdict_code(const std::string& v, double period) {
  if (v.empty()) return NAN;
  if (v == "periodic") return period > 1 ? 1 : 0;
  if (v == "quasi_periodic") return 2;
  if (v == "chaotic") return 3;
  return 4;
}

void SeedVerdict::add(const RunRow& row) {
  const double c = verdict_code(row.text("chaos_verdict"), row.num("chaos_period"));
  if (std::isnan(c)) return;
  const double k = c <= 1 ? row.num("chaos_period") : NAN;  // periodic: its k (NaN != any k: they differ)
  period = analysed == 0 || period == k ? k : NAN;
  code = analysed == 0 || code == c ? c : kVerdictMixed;
  ++analysed;
  chaotic += row.text("chaos_verdict") == "chaotic" ? 1 : 0;
}

std::string verdict_legend() {
  std::string s;
  for (const auto& v : kVerdictCodes) {
    if (!s.empty()) s += ", ";
    s += table_text(v.code) + " " + v.legend;
  }
  return s;
}

const std::vector<double>& Map::mean(std::string_view column) const {
  for (const auto& q : quantities)
    if (column == kRunColumns[q.column].name) return q.mean;
  throw std::out_of_range("no map of " + std::string(column));
}

namespace {

// The run columns with a map, in table order.
std::vector<std::size_t> mapped_columns() {
  std::vector<std::size_t> cols;
  for (std::size_t c = 0; c < kRunColumnCount; ++c)
    if (kRunColumns[c].map) cols.push_back(c);
  return cols;
}

std::string std_name(const RunColumn& col) { return std::string(col.name) + "_std"; }

// The runs of each map: one map per geometry and value combination of the other axes.
struct Grouping {
  std::vector<Map> maps;
  std::vector<std::vector<const ManifestRun*>> members;
};

Grouping group_runs(const Manifest& m) {
  // every column besides U, U_r, f, seed and geometry is held fixed within a map
  std::vector<int> extra_num;
  for (std::size_t c = 0; c < m.numeric_columns.size(); ++c) {
    const auto& k = m.numeric_columns[c];
    if (k != "U" && k != "U_r" && k != "f" && k != "seed" && k != "path_order" && k != "refine_level") extra_num.push_back(static_cast<int>(c));
  }
  // a continuation plan: one map per branch (the paths of the seeds are averaged as seeds are)
  std::vector<int> extra_text;
  for (std::size_t c = 0; c < m.text_columns.size(); ++c)
    if (m.text_columns[c] != "geometry" && m.text_columns[c] != "path" && m.text_columns[c] != "predecessor") extra_text.push_back(static_cast<int>(c));

  Grouping g;
  std::map<std::string, std::size_t> index;
  for (const auto& r : m.runs) {
    std::string name = r.geometry;
    std::vector<std::pair<std::string, std::string>> fixed;
    for (int c : extra_num) fixed.emplace_back(m.numeric_columns[c], table_text(r.numbers[c]));
    for (int c : extra_text) fixed.emplace_back(m.text_columns[c], r.texts[c]);
    for (const auto& [k, v] : fixed) name += "," + k + "=" + v;
    auto [it, fresh] = index.emplace(name, g.maps.size());
    if (fresh) {
      Map mp;
      mp.name = name;
      mp.geometry = r.geometry;
      mp.fixed = fixed;
      g.maps.push_back(std::move(mp));
      g.members.emplace_back();
    }
    g.members[it->second].push_back(&r);
  }
  return g;
}

// A successful run's verdict and accuracy note into its cell.
void add_verdict_and_note(Map& mp, std::size_t cell, const RunRow& row, std::size_t& noted) {
  if (const std::string& note = row.text("accuracy_note"); !note.empty()) {
    ++mp.below_validated[cell];
    if (noted++ == 0) mp.warning = note;
  }
  SeedVerdict v{mp.verdict[cell], mp.period[cell], mp.analysed[cell], mp.chaotic[cell]};
  v.add(row);
  mp.verdict[cell] = v.code;
  mp.period[cell] = v.period;
  mp.analysed[cell] = v.analysed;
  mp.chaotic[cell] = v.chaotic;
}

void fill_map(Map& mp, const std::vector<const ManifestRun*>& members, const std::map<std::string, RunRow>& rows, std::size_t iU,
              std::size_t iUr, std::size_t iF) {
  std::map<double, double> u_r;
  std::set<double> fs_;
  for (const auto* r : members) {
    u_r.emplace(r->numbers[iU], r->numbers[iUr]);
    fs_.insert(r->numbers[iF]);
  }
  for (const auto& [u, ur] : u_r) { mp.U.push_back(u); mp.U_r.push_back(ur); }
  mp.f.assign(fs_.begin(), fs_.end());
  const std::size_t nF = mp.f.size(), n = mp.U.size() * nF;
  const auto cols = mapped_columns();
  std::vector<std::vector<Acc>> acc(cols.size(), std::vector<Acc>(n));
  for (auto* v : {&mp.runs, &mp.failed, &mp.analysed, &mp.chaotic, &mp.below_validated}) v->assign(n, 0);
  mp.verdict.assign(n, NAN);
  mp.period.assign(n, NAN);
  std::size_t noted = 0, with_result = 0;
  for (const auto* r : members) {
    const auto a = static_cast<std::size_t>(std::lower_bound(mp.U.begin(), mp.U.end(), r->numbers[iU]) - mp.U.begin());
    const auto b = static_cast<std::size_t>(std::lower_bound(mp.f.begin(), mp.f.end(), r->numbers[iF]) - mp.f.begin());
    const std::size_t cell = a * nF + b;
    ++mp.runs[cell];
    auto it = rows.find(r->id);
    if (it == rows.end()) continue;
    if (it->second.failed()) { ++mp.failed[cell]; continue; }
    ++with_result;
    add_verdict_and_note(mp, cell, it->second, noted);
    for (std::size_t k = 0; k < cols.size(); ++k) acc[k][cell].add(it->second.numbers[cols[k]]);
  }
  if (noted) mp.warning = std::to_string(noted) + " of " + std::to_string(with_result) + " runs " + mp.warning;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    Map::Quantity q{cols[k], {}, {}};
    for (const Acc& x : acc[k]) q.mean.push_back(x.mean());
    if (kRunColumns[cols[k]].map_std)
      for (const Acc& x : acc[k]) q.std.push_back(x.stddev());
    mp.quantities.push_back(std::move(q));
  }
}

}  // namespace

namespace {

// Map::regions: the nearest cell run (ties: the first in row-major order) gives its verdict.
void fill_regions(Map& mp) {
  const std::size_t nU = mp.U.size(), nF = mp.f.size();
  if (std::all_of(mp.runs.begin(), mp.runs.end(), [](std::int64_t r) { return r > 0; })) return;
  const auto scaled = [](const std::vector<double>& x, std::size_t i) { return x.size() > 1 ? (x[i] - x.front()) / (x.back() - x.front()) : 0.0; };
  mp.regions = mp.verdict;
  for (std::size_t a = 0; a < nU; ++a)
    for (std::size_t b = 0; b < nF; ++b) {
      if (mp.runs[a * nF + b] > 0) continue;
      double best = INFINITY;
      for (std::size_t c = 0; c < nU * nF; ++c) {
        if (mp.runs[c] == 0) continue;
        const double du = scaled(mp.U_r, a) - scaled(mp.U_r, c / nF), df = scaled(mp.f, b) - scaled(mp.f, c % nF), d = du * du + df * df;
        if (d < best) best = d, mp.regions[a * nF + b] = mp.verdict[c];
      }
    }
}

}  // namespace

std::vector<Map> build_maps(const Manifest& m, const std::map<std::string, RunRow>& rows) {
  const auto col = [&](const char* name) { return static_cast<std::size_t>(m.column(name)); };
  Grouping g = group_runs(m);
  for (std::size_t k = 0; k < g.maps.size(); ++k) {
    fill_map(g.maps[k], g.members[k], rows, col("U"), col("U_r"), col("f"));
    if (!m.refine_axes.empty()) fill_regions(g.maps[k]);
  }
  return std::move(g.maps);
}

namespace {
// Each point's share of the axis: half the gap to each neighbour, the ends reaching to the
// outermost points; one value: 1.
std::vector<double> extents(const std::vector<double>& x) {
  if (x.size() < 2) return std::vector<double>(x.size(), 1.0);
  std::vector<double> w(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) w[i] = 0.5 * (x[std::min(i + 1, x.size() - 1)] - x[i > 0 ? i - 1 : 0]);
  return w;
}
}  // namespace

AnswerSummary where_the_answer_stands(const Map& mp) {
  AnswerSummary a;
  a.fraction.assign(std::size(kVerdictCodes), 0.0);
  const std::vector<double> wU = extents(mp.U_r), wF = extents(mp.f);
  const std::vector<double>& eta = mp.mean("eta");
  double total = 0, eta_area = 0, eta_sum = 0;
  for (std::size_t iU = 0; iU < mp.U.size(); ++iU)
    for (std::size_t iF = 0; iF < mp.f.size(); ++iF) {
      // (a refined map: its verdict regions, which give the cells not run their nearest point's verdict)
      const double w = wU[iU] * wF[iF], code = mp.at(mp.regions.empty() ? mp.verdict : mp.regions, iU, iF);
      total += w;
      if (std::isnan(code)) {
        a.not_analysed += w;
        continue;
      }
      a.fraction[static_cast<std::size_t>(code)] += w;
      if (!verdict_not_chaotic(code) || !std::isfinite(mp.at(eta, iU, iF))) continue;
      const double e = mp.at(eta, iU, iF);
      ++a.not_chaotic_cells;
      eta_area += w, eta_sum += w * e;
      if (!(e <= a.eta_max)) a.eta_max = e, a.eta_max_U_r = mp.U_r[iU], a.eta_max_f = mp.f[iF];
    }
  if (total > 0) {
    for (double& x : a.fraction) x /= total;
    a.not_analysed /= total;
  }
  if (eta_area > 0) a.eta_mean = eta_sum / eta_area;
  return a;
}

std::string answer_line(const Map& mp, const AnswerSummary& a) {
  char buf[160];
  std::string out = mp.name + ":";
  const char* sep = " ";
  for (std::size_t k = 0; k < a.fraction.size(); ++k)
    if (a.fraction[k] > 0) {
      std::snprintf(buf, sizeof buf, "%s%s %.0f %%", sep, kVerdictCodes[k].legend, 100.0 * a.fraction[k]);
      out += buf, sep = ", ";
    }
  if (a.not_analysed > 0) {
    std::snprintf(buf, sizeof buf, "%snot analysed %.0f %%", sep, 100.0 * a.not_analysed);
    out += buf;
  }
  out += " of the mapped (U/r, f) area; eta where not chaotic: ";
  if (a.not_chaotic_cells == 0) return out + "no such cell";
  std::snprintf(buf, sizeof buf, "max %.3g at U = %gr, f = %g Hz, area mean %.3g (%zu of %zu cells)", a.eta_max, a.eta_max_U_r, a.eta_max_f,
                a.eta_mean, a.not_chaotic_cells, mp.U.size() * mp.f.size());
  return out + buf;
}

namespace {

// Where the answer stands (where_the_answer_stands) in the map's group: one number per verdict
// code over the coordinate verdict_code (codes, CF flags words), and eta where not chaotic.
void write_answer(const h5::Group& mg, const Map& mp, const std::vector<double>& codes, const std::string& words) {
  const AnswerSummary a = where_the_answer_stands(mp);
  const h5::Dataset fr = mg.write("verdict_area_fraction", a.fraction, "1");
  fr.attr("long_name", std::string("fraction of the mapped (U/r, f) region with each chaos verdict (cells weighted by their extent)"));
  fr.attr("not_analysed", a.not_analysed);
  const h5::Dataset code = mg.write("verdict_code", codes, "1");  // its coordinate: which code each entry is
  code.attr("flag_values", codes);
  code.attr("flag_meanings", words);
  code.make_scale("verdict_code");
  mg.dimension(code);
  for (const auto& [name, value, long_name] : {std::tuple{"eta_max_not_chaotic", a.eta_max, "largest seed-mean loss factor of the cells periodic or quasi-periodic"},
                                               std::tuple{"eta_mean_not_chaotic", a.eta_mean, "area-weighted mean loss factor over the cells periodic or quasi-periodic"}}) {
    const h5::Dataset d = mg.write_scalar(name, value, "1");
    d.attr("long_name", std::string(long_name));
  }
  mg.dataset("eta_max_not_chaotic").attr("U_r", a.eta_max_U_r);
  mg.dataset("eta_max_not_chaotic").attr("f", a.eta_max_f);
}

}  // namespace

void write_maps(const h5::Group& parent, const std::vector<Map>& maps) {
  const h5::Group g = parent.create_group("maps");
  g.attr("description",
         std::string("per geometry (and value of any other axis): maps over (U, f) with U and f as dimension scales; replicate seeds averaged"));
  for (const auto& mp : maps) {
    const h5::Group mg = g.create_group(mp.name);
    mg.attr("geometry", mp.geometry);
    if (!mp.warning.empty()) mg.attr("warning", mp.warning);
    for (const auto& [k, v] : mp.fixed) mg.attr(k, v);
    const h5::Dataset U = mg.write("U", mp.U, "m"), F = mg.write("f", mp.f, "Hz");
    mg.write("U_r", mp.U_r, "1");
    U.make_scale("U");
    F.make_scale("f");
    const std::size_t nU = mp.U.size(), nF = mp.f.size();
    auto attach = [&](const h5::Dataset& d, const std::string& long_name) {
      d.attach_scale(U, 0);
      d.attach_scale(F, 1);
      d.label_dim(0, "U");
      d.label_dim(1, "f");
      d.attr("long_name", long_name);
      d.attr("coordinates", std::string("U_r"));  // CF: U_r along U beside the map
    };
    auto real = [&](const std::string& name, const std::vector<double>& v, const std::string& long_name, const char* unit) {
      h5::Dataset d = mg.write_matrix(name, v.data(), nU, nF, unit);
      attach(d, long_name);
      return d;
    };
    for (const auto& q : mp.quantities) {  // the mapped run columns
      const RunColumn& col = kRunColumns[q.column];
      const h5::Dataset mean = real(col.name, q.mean, col.map, col.unit);
      if (col.map_std) {
        real(std_name(col), q.std, "standard deviation of " + std::string(col.heading ? col.heading : col.name) + " over replicate seeds",
             col.unit);
        mean.attr("ancillary_variables", std_name(col));  // CF: its seed scatter, the plots' error bars
      }
    }
    real("chaos_verdict", mp.verdict, "chaos verdict of the primary-mass response (the seeds' common verdict, or mixed)", "1");
    real("chaos_period", mp.period, "k of the seeds' common periodic verdict (NaN: not all periodic with one k)", "1");
    if (!mp.regions.empty())
      real("chaos_verdict_regions", mp.regions, "chaos verdict regions of a refined map: a cell not run takes the verdict of the nearest cell run", "1");
    struct Count { const char* name; const std::vector<std::int64_t>& v; const char* long_name; };
    const Count counts[] = {
        {"runs", mp.runs, "planned runs in the cell"},
        {"failed", mp.failed, "failed runs in the cell"},
        {"analysed_runs", mp.analysed, "runs of the cell with a chaos verdict"},
        {"chaotic_runs", mp.chaotic, "runs of the cell whose verdict is chaotic"},
        {"below_validated_runs", mp.below_validated, "runs of the cell shorter or coarser than the run-time/error study validated"},
    };
    for (const auto& q : counts) attach(mg.write_matrix(q.name, q.v.data(), nU, nF, "1"), q.long_name);
    mg.dimension(U);  // U_r, a coordinate along U
    const h5::Dataset verdict = mg.dataset("chaos_verdict");
    verdict.attr("legend", verdict_legend());
    verdict.attr("ancillary_variables", std::string(mp.regions.empty() ? "chaos_period analysed_runs chaotic_runs"
                                                                        : "chaos_period analysed_runs chaotic_runs chaos_verdict_regions"));  // a cell's label
    std::vector<double> codes;  // CF flags: the codes in the data's type, one word each
    std::string words;
    for (const auto& v : kVerdictCodes) {
      codes.push_back(v.code);
      if (!words.empty()) words += ' ';
      words += v.flag;
    }
    verdict.attr("flag_values", codes);
    verdict.attr("flag_meanings", words);
    write_answer(mg, mp, codes, words);
  }
}

std::vector<std::string> write_maps_csv(const std::string& maps_dir, const std::vector<Map>& maps) {
  fs::create_directories(maps_dir);
  std::vector<std::string> files;
  for (const auto& mp : maps) {
    std::string fname = mp.name;
    for (char& c : fname)
      if (c == '/' || c == ' ' || c == ',' || c == '=') c = c == '=' ? '-' : '_';
    const std::string path = maps_dir + "/" + fname + ".csv";
    std::ofstream out(path, std::ios::trunc);
    out << "geometry";
    for (const auto& kv : mp.fixed) out << "," << kv.first;
    out << ",U_m,U_r,f_Hz,runs,failed";
    for (const auto& q : mp.quantities) {
      const RunColumn& col = kRunColumns[q.column];
      out << "," << col.name << (col.map_std ? "," + std_name(col) : "");
    }
    out << ",chaos_verdict_code,analysed_runs,chaotic_runs,below_validated_runs,chaos_period\n";
    for (std::size_t a = 0; a < mp.U.size(); ++a)
      for (std::size_t b = 0; b < mp.f.size(); ++b) {
        const std::size_t c = a * mp.f.size() + b;
        out << mp.geometry;
        for (const auto& kv : mp.fixed) out << "," << kv.second;
        out << "," << table_text(mp.U[a]) << "," << table_text(mp.U_r[a]) << "," << table_text(mp.f[b]) << "," << mp.runs[c] << "," << mp.failed[c];
        for (const auto& q : mp.quantities) {
          out << "," << table_text(q.mean[c]);
          if (!q.std.empty()) out << "," << table_text(q.std[c]);
        }
        out << "," << table_text(mp.verdict[c]) << "," << mp.analysed[c] << "," << mp.chaotic[c] << "," << mp.below_validated[c] << ","
            << table_text(mp.period[c]) << "\n";
      }
    if (!out.flush()) throw h5::Error("cannot write " + path);
    files.push_back(path);
  }
  return files;
}

std::vector<std::string> map_names(const std::string& store_path) {
  const h5::File f(store_path, h5::File::Mode::read);
  const h5::Group root = f.root();
  if (!root.exists("maps")) return {};
  return root.open_group("maps").link_names();
}

}  // namespace gds::sweep
