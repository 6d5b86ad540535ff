#include "sweeps/maps.hpp"

#include <hdf5_hl.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "engine/h5.hpp"
#include "sweeps/h5util.hpp"

namespace gds::sweep {

namespace fs = std::filesystem;

namespace {

std::string num_text(double v) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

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

std::vector<Map> build_maps(const Manifest& m, const std::map<std::string, RunRow>& rows) {
  const int iU = m.column("U"), iUr = m.column("U_r"), iF = m.column("f");
  // every column besides U, U_r, f, seed and geometry is held fixed within a map
  std::vector<int> extra_num;
  for (std::size_t c = 0; c < m.numeric_columns.size(); ++c) {
    const auto& k = m.numeric_columns[c];
    if (k != "U" && k != "U_r" && k != "f" && k != "seed" && k != "path_order") extra_num.push_back(static_cast<int>(c));
  }
  // a continuation plan: one map per branch (the paths of the seeds are averaged as seeds are)
  std::vector<int> extra_text;
  for (std::size_t c = 0; c < m.text_columns.size(); ++c)
    if (m.text_columns[c] != "geometry" && m.text_columns[c] != "path" && m.text_columns[c] != "predecessor") extra_text.push_back(static_cast<int>(c));

  std::vector<Map> maps;
  std::map<std::string, std::size_t> index;
  std::vector<std::vector<const ManifestRun*>> members;
  for (const auto& r : m.runs) {
    std::string name = r.geometry;
    std::vector<std::pair<std::string, std::string>> fixed;
    for (int c : extra_num) fixed.emplace_back(m.numeric_columns[c], num_text(r.numbers[c]));
    for (int c : extra_text) fixed.emplace_back(m.text_columns[c], r.texts[c]);
    for (const auto& [k, v] : fixed) name += "," + k + "=" + v;
    auto [it, fresh] = index.emplace(name, maps.size());
    if (fresh) {
      Map mp;
      mp.name = name;
      mp.geometry = r.geometry;
      mp.fixed = fixed;
      maps.push_back(std::move(mp));
      members.emplace_back();
    }
    members[it->second].push_back(&r);
  }

  for (std::size_t k = 0; k < maps.size(); ++k) {
    Map& mp = maps[k];
    std::map<double, double> u_r;
    std::set<double> fs_;
    for (const auto* r : members[k]) {
      u_r.emplace(r->numbers[iU], r->numbers[iUr]);
      fs_.insert(r->numbers[iF]);
    }
    for (const auto& [u, ur] : u_r) { mp.U.push_back(u); mp.U_r.push_back(ur); }
    mp.f.assign(fs_.begin(), fs_.end());
    const std::size_t nU = mp.U.size(), nF = mp.f.size();
    std::vector<Acc> eta(nU * nF), mr(nU * nF), ag(nU * nF);
    mp.runs.assign(nU * nF, 0);
    mp.failed.assign(nU * nF, 0);
    mp.verdict.assign(nU * nF, NAN);
    mp.analysed.assign(nU * nF, 0);
    mp.below_validated.assign(nU * nF, 0);
    std::size_t noted = 0, with_result = 0;
    mp.chaotic.assign(nU * nF, 0);
    for (const auto* r : members[k]) {
      const std::size_t a = static_cast<std::size_t>(std::lower_bound(mp.U.begin(), mp.U.end(), r->numbers[iU]) - mp.U.begin());
      const std::size_t b = static_cast<std::size_t>(std::lower_bound(mp.f.begin(), mp.f.end(), r->numbers[iF]) - mp.f.begin());
      const std::size_t cell = a * nF + b;
      ++mp.runs[cell];
      auto it = rows.find(r->id);
      if (it == rows.end()) continue;
      if (it->second.failed()) { ++mp.failed[cell]; continue; }
      ++with_result;
      if (const std::string& note = it->second.text("accuracy_note"); !note.empty()) {
        ++mp.below_validated[cell];
        if (noted++ == 0) mp.warning = note;
      }
      const double code = verdict_code(it->second.text("chaos_verdict"), it->second.num("chaos_period"));
      if (!std::isnan(code)) {
        mp.verdict[cell] = mp.analysed[cell] == 0 || mp.verdict[cell] == code ? code : kVerdictMixed;
        ++mp.analysed[cell];
        mp.chaotic[cell] += it->second.text("chaos_verdict") == "chaotic" ? 1 : 0;
      }
      eta[cell].add(it->second.num("eta"));
      mr[cell].add(it->second.num("mass_ratio"));
      ag[cell].add(it->second.num("A_G_over_g"));
    }
    if (noted) mp.warning = std::to_string(noted) + " of " + std::to_string(with_result) + " runs " + mp.warning;
    for (std::size_t c = 0; c < nU * nF; ++c) {
      mp.eta.push_back(eta[c].mean());
      mp.eta_std.push_back(eta[c].stddev());
      mp.mass_ratio.push_back(mr[c].mean());
      mp.mass_ratio_std.push_back(mr[c].stddev());
      mp.A_G_over_g.push_back(ag[c].mean());
    }
  }
  return maps;
}

void write_maps(hid_t parent, const std::vector<Map>& maps) {
  const h5u::Obj g = h5u::group(parent, "maps");
  h5u::attr(g.id, "description",
            "per geometry (and value of any other axis): maps over (U, f) with U and f as dimension scales; replicate seeds averaged");
  for (const auto& mp : maps) {
    const h5u::Obj mg = h5u::group(g.id, mp.name);
    h5u::attr(mg.id, "geometry", mp.geometry);
    if (!mp.warning.empty()) h5u::attr(mg.id, "warning", mp.warning);
    for (const auto& [k, v] : mp.fixed) h5u::attr(mg.id, k, v);
    h5u::doubles(mg.id, "U", mp.U, "m");
    h5u::doubles(mg.id, "f", mp.f, "Hz");
    h5u::doubles(mg.id, "U_r", mp.U_r, "1");
    const h5u::Obj U = h5u::open(mg.id, "U"), F = h5u::open(mg.id, "f");
    H5DSset_scale(U.id, "U");
    H5DSset_scale(F.id, "f");
    const std::size_t nU = mp.U.size(), nF = mp.f.size();
    auto attach = [&](const std::string& name, const std::string& long_name) {
      const h5u::Obj d = h5u::open(mg.id, name);
      H5DSattach_scale(d.id, U.id, 0);
      H5DSattach_scale(d.id, F.id, 1);
      H5DSset_label(d.id, 0, "U");
      H5DSset_label(d.id, 1, "f");
      h5u::attr(d.id, "long_name", long_name);
    };
    // every [U][f] matrix of a map, with its description: a new map quantity is one line here
    struct Real { const char* name; const std::vector<double>& v; const char* long_name; };
    struct Count { const char* name; const std::vector<long long>& v; const char* long_name; };
    const Real reals[] = {
        {"eta", mp.eta, "loss factor eta = tan(phi), eq. (5)"},
        {"eta_std", mp.eta_std, "standard deviation of eta over replicate seeds"},
        {"mass_ratio", mp.mass_ratio, "apparent mass of the grains over their mass m/m_p, eq. (6)"},
        {"mass_ratio_std", mp.mass_ratio_std, "standard deviation of m/m_p over replicate seeds"},
        {"A_G_over_g", mp.A_G_over_g, "scaled acceleration A_G/g"},
        {"chaos_verdict", mp.verdict, "chaos verdict of the primary-mass response (the seeds' common verdict, or mixed)"},
    };
    const Count counts[] = {
        {"runs", mp.runs, "planned runs in the cell"},
        {"failed", mp.failed, "failed runs in the cell"},
        {"analysed_runs", mp.analysed, "runs of the cell with a chaos verdict"},
        {"chaotic_runs", mp.chaotic, "runs of the cell whose verdict is chaotic"},
        {"below_validated_runs", mp.below_validated, "runs of the cell shorter or coarser than the run-time/error study validated"},
    };
    for (const auto& q : reals) {
      h5u::matrix(mg.id, q.name, q.v, nU, nF, "1");
      attach(q.name, q.long_name);
    }
    for (const auto& q : counts) {
      h5u::int_matrix(mg.id, q.name, q.v, nU, nF, "1");
      attach(q.name, q.long_name);
    }
    {
      const h5u::Obj d = h5u::open(mg.id, "chaos_verdict");
      h5u::attr(d.id, "legend", kVerdictLegend);
    }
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
    out << ",U_m,U_r,f_Hz,runs,failed,eta,eta_std,mass_ratio,mass_ratio_std,A_G_over_g,chaos_verdict_code,analysed_runs,chaotic_runs,below_validated_runs\n";
    for (std::size_t a = 0; a < mp.U.size(); ++a)
      for (std::size_t b = 0; b < mp.f.size(); ++b) {
        const std::size_t c = a * mp.f.size() + b;
        out << mp.geometry;
        for (const auto& kv : mp.fixed) out << "," << kv.second;
        out << "," << num_text(mp.U[a]) << "," << num_text(mp.U_r[a]) << "," << num_text(mp.f[b]) << "," << mp.runs[c] << ","
            << mp.failed[c] << "," << num_text(mp.eta[c]) << "," << num_text(mp.eta_std[c]) << "," << num_text(mp.mass_ratio[c]) << ","
            << num_text(mp.mass_ratio_std[c]) << "," << num_text(mp.A_G_over_g[c]) << "," << num_text(mp.verdict[c]) << ","
            << mp.analysed[c] << "," << mp.chaotic[c] << "," << mp.below_validated[c] << "\n";
      }
    if (!out.flush()) throw h5::Error("cannot write " + path);
    files.push_back(path);
  }
  return files;
}

namespace {
herr_t collect(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> map_names(const std::string& store_path) {
  h5::quiet_errors();
  std::vector<std::string> names;
  const hid_t f = H5Fopen(store_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw h5::Error("cannot open " + store_path);
  const hid_t g = H5Gopen2(f, "maps", H5P_DEFAULT);
  if (g >= 0) {
    hsize_t idx = 0;
    H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect, &names);
    H5Gclose(g);
  }
  H5Fclose(f);
  return names;
}

}  // namespace gds::sweep
