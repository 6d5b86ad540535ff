#include "engine/system/system_state.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace gds {

void read_rows(const h5::Group& g, const std::string& name, SoA3& a) {
  std::size_t rows = 0, cols = 0;
  const auto v = g.read_matrix(name, rows, cols);
  if (cols != 3 && rows != 0) throw h5::Error(name + ": expected 3 columns");
  a.resize(static_cast<Eigen::Index>(rows), 3);
  for (std::size_t i = 0; i < rows; ++i)
    for (int c = 0; c < 3; ++c) a(static_cast<Eigen::Index>(i), c) = v[i * 3 + c];
}
void write_rows(const h5::Group& g, const std::string& name, const SoA3& a) {
  g.write_matrix(name, soa_to_rows(a).data(), static_cast<std::size_t>(a.rows()), 3);
}

namespace {

std::vector<std::int64_t> ints(const std::vector<int>& v) { return {v.begin(), v.end()}; }
std::vector<int> ints_back(const std::vector<std::int64_t>& v) { return {v.begin(), v.end()}; }

void write_lists(const h5::Group& l, const NeighborLists& L) {
  l.write("pair_i", ints(L.pair_i));
  l.write("pair_j", ints(L.pair_j));
  Surfaces::for_each([&](auto kind) { decltype(kind)::write(l, list_of<decltype(kind)>(L.surfaces)); });
}

NeighborLists read_lists(const h5::Group& l, int n, const CavityGeometry& geo) {
  NeighborLists L;
  L.pair_i = ints_back(l.read_ints("pair_i"));
  L.pair_j = ints_back(l.read_ints("pair_j"));
  auto bad_index = [n](const std::vector<int>& v) { return std::any_of(v.begin(), v.end(), [n](int i) { return i < 0 || i >= n; }); };
  if (L.pair_i.size() != L.pair_j.size() || bad_index(L.pair_i) || bad_index(L.pair_j)) throw h5::Error("corrupt neighbour lists");
  Surfaces::for_each([&](auto kind) { list_of<decltype(kind)>(L.surfaces) = decltype(kind)::read(l, n, geo); });
  return L;
}

}  // namespace

void write_system_state(const h5::Group& root, const System& sys) {
  root.attr("step", static_cast<std::int64_t>(sys.step_index()));
  root.attr("time", sys.time());

  const auto g = root.create_group("grains");
  write_rows(g, "x", sys.grains().x);
  write_rows(g, "v", sys.grains().v);
  write_rows(g, "w", sys.grains().w);
  write_rows(g, "f", sys.grains().f);
  write_rows(g, "tau", sys.grains().tau);

  const auto& c = sys.cavity();
  const auto& last = sys.forces();
  const auto& e = sys.energy();
  const auto s = root.create_group("system");
  s.write("cavity", std::vector<double>{c.z, c.zdot, c.zacc});
  s.write("last_forces", std::vector<double>{last.F, last.F_part, last.dissipation_W, last.max_overlap_m});
  s.write("energy", std::vector<double>{e.work_F, e.dissipated, e.E0, e.power_F, e.power_D});
  s.attr("displacement_bound", sys.displacement_bound().surface);  // relative to the cavity (eq. 8)
  s.attr("pair_displacement_bound", sys.displacement_bound().pair);
  s.attr("rebuilds", static_cast<std::int64_t>(sys.rebuild_count()));

  const auto l = root.create_group("lists");
  l.attr("skin", sys.scene().neighbor.skin_m);  // the lists hold the pairs within 2r + this
  write_lists(l, sys.lists());
}

void read_system_state(const h5::Group& root, System& sys) {
  const auto g = root.open_group("grains");
  GrainState& gs = sys.grains();
  read_rows(g, "x", gs.x);
  read_rows(g, "v", gs.v);
  read_rows(g, "w", gs.w);
  read_rows(g, "f", gs.f);
  read_rows(g, "tau", gs.tau);
  if (gs.size() != sys.scene().particles.count) throw h5::Error("grain count differs");
  for (const SoA3* a : {&gs.v, &gs.w, &gs.f, &gs.tau})
    if (a->rows() != gs.x.rows()) throw h5::Error("grain arrays differ in length");

  const auto s = root.open_group("system");
  const auto c = s.read_doubles("cavity");
  const auto lf = s.read_doubles("last_forces");
  const auto en = s.read_doubles("energy");
  if (c.size() != 3 || lf.size() != 4 || en.size() != 5) throw h5::Error("system state has the wrong size");
  sys.cavity() = {c[0], c[1], c[2]};
  sys.energy() = {en[0], en[1], en[2], en[3], en[4]};

  const int n = gs.size();
  const auto l = root.open_group("lists");
  const NeighborLists L = read_lists(l, n, sys.geometry());
  // A state written before the pair bound was kept has the cavity's alone, which bounds the pairs
  // too (eq. 8 holds for any common motion, the cavity's included).
  const double surface = s.attr_double("displacement_bound");
  const double pair = s.has_attr("pair_displacement_bound") ? s.attr_double("pair_displacement_bound") : surface;
  sys.restore_internals(L, {lf[0], lf[1], lf[2], lf[3]}, {pair, surface}, static_cast<int>(s.attr_int("rebuilds")));
  // Lists built with another skin (a run file's final state read back for a continued point under
  // other skins, or a state written before the skin was recorded) are not valid for this scene's
  // rebuild criterion: rebuilt at the present positions. The skins change no result, so neither
  // does this rebuild (NeighborList.SkinsChangeNoResult); only the rebuild count shows it.
  if (!l.has_attr("skin") || l.attr_double("skin") != sys.scene().neighbor.skin_m) sys.rebuild_neighbors();
  sys.set_clock(root.attr_double("time"), root.attr_int("step"));
}

}  // namespace gds
