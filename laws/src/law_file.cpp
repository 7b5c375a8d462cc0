// Law file: one LawSet in HDF5 (C++ API, H5Cpp.h).
//
// Schema, format_version 1 (also in README.md, "Law file"):
//   /                      attributes
//     format               string  "segflux-laws"
//     format_version       int     1
//     provisional          int     1 while any part is not DEM-calibrated, else 0
//     provisional_parts    string  which parts are provisional and why
//     provenance_source    string  e.g. the campaign file, or "built-in: ..."
//     provenance_command   string  command line that produced the file
//     provenance_version   string  segflux version
//     provenance_date      string  ISO 8601 UTC
//   /rheology              group; attributes
//     form                 string  "linear" | "jop"
//     mu_c b mu_2 I_0 phi_c a_phi                    double (rheology.hpp)
//     mu_c_err b_err mu_2_err I_0_err phi_c_err a_phi_err   double, standard errors (0: unknown)
//   /F /G /drag /diffusivity   one optional group per table (absent group = absent table)
//     x                    double [nx]        μ for F, G; I for drag, diffusivity
//     ratio                double [nr]        size ratios R = d_c/d of the rows
//     value                double [nr][nx]    row-major, one row per ratio
//     stderr               double [nr][nx]    standard error, NaN where unknown
//     count                int    [nr][nx]    number of DEM runs behind each node
//     attributes: x_name (string, "mu" | "I"), ratio_interpolation (string,
//     "none" | "log"), ratio_independent (int 0/1)
// Writing goes to "<path>.tmp", which is renamed to <path> once complete, so a
// reader never sees a half-written file. Every error names the file and the
// group, dataset or attribute concerned.
#include <H5Cpp.h>

#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "segflux/laws/law_set.hpp"

namespace segflux::laws {
namespace {

constexpr const char* kFormat = "segflux-laws";
constexpr int kFormatVersion = 1;
const char* const kTableNames[] = {"F", "G", "drag", "diffusivity"};

// The Debian HDF5 build is not thread-safe; serialise our calls into it.
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

std::optional<Table>& table_slot(LawSet& s, const std::string& name) {
  if (name == "F") return s.F;
  if (name == "G") return s.G;
  if (name == "drag") return s.drag;
  return s.diffusivity;
}
const std::optional<Table>& table_slot(const LawSet& s, const std::string& name) {
  return table_slot(const_cast<LawSet&>(s), name);
}

// ---- writing ---------------------------------------------------------------

void put_string(H5::H5Object& obj, const char* name, const std::string& v) {
  const H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  H5::Attribute a = obj.createAttribute(name, st, H5::DataSpace(H5S_SCALAR));
  a.write(st, v);
}
void put_double(H5::H5Object& obj, const char* name, double v) {
  H5::Attribute a = obj.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_DOUBLE, &v);
}
void put_int(H5::H5Object& obj, const char* name, int v) {
  H5::Attribute a = obj.createAttribute(name, H5::PredType::NATIVE_INT, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_INT, &v);
}
template <class T>
void put_dataset(H5::Group& g, const char* name, const std::vector<T>& v, std::size_t nr, std::size_t nx,
                 int rank) {
  const hsize_t dims[2] = {rank == 1 ? static_cast<hsize_t>(v.size()) : nr, nx};
  const H5::DataSpace sp(rank, dims);
  const H5::PredType& t = std::is_same_v<T, int> ? H5::PredType::NATIVE_INT : H5::PredType::NATIVE_DOUBLE;
  H5::DataSet ds = g.createDataSet(name, t, sp);
  ds.write(v.data(), t);
}

void write_all(const std::string& file, const LawSet& s, std::string& where) {
  H5::H5File f(file, H5F_ACC_TRUNC);
  where = "root attributes";
  put_string(f, "format", kFormat);
  put_int(f, "format_version", kFormatVersion);
  put_int(f, "provisional", s.provisional ? 1 : 0);
  put_string(f, "provisional_parts", s.provisional_parts);
  put_string(f, "provenance_source", s.provenance.source);
  put_string(f, "provenance_command", s.provenance.command);
  put_string(f, "provenance_version", s.provenance.version);
  put_string(f, "provenance_date", s.provenance.date);

  where = "/rheology";
  H5::Group r = f.createGroup("/rheology");
  const Rheology& h = s.rheology;
  put_string(r, "form", to_string(h.form));
  const std::pair<const char*, double> params[] = {
      {"mu_c", h.mu_c},         {"b", h.b},         {"mu_2", h.mu_2},         {"I_0", h.I_0},
      {"phi_c", h.phi_c},       {"a_phi", h.a_phi}, {"mu_c_err", h.mu_c_err}, {"b_err", h.b_err},
      {"mu_2_err", h.mu_2_err}, {"I_0_err", h.I_0_err}, {"phi_c_err", h.phi_c_err}, {"a_phi_err", h.a_phi_err}};
  for (const auto& [k, v] : params) put_double(r, k, v);

  for (const char* name : kTableNames) {
    const std::optional<Table>& t = table_slot(s, name);
    if (!t) continue;
    where = std::string("/") + name;
    H5::Group g = f.createGroup(where);
    const std::size_t nr = t->ratios().size(), nx = t->x().size();
    put_dataset(g, "x", t->x(), nr, nx, 1);
    put_dataset(g, "ratio", t->ratios(), nr, nx, 1);
    put_dataset(g, "value", t->values(), nr, nx, 2);
    put_dataset(g, "stderr", t->stderrs(), nr, nx, 2);
    put_dataset(g, "count", t->counts(), nr, nx, 2);
    put_string(g, "x_name", t->x_name());
    put_string(g, "ratio_interpolation", to_string(t->ratio_interpolation()));
    put_int(g, "ratio_independent", t->ratio_independent() ? 1 : 0);
  }
  where = "closing the file";
  f.close();
}

// ---- reading ---------------------------------------------------------------

struct Reader {
  std::string file;
  [[noreturn]] void fail(const std::string& where, const std::string& msg) const {
    throw std::runtime_error("law file " + file + ": " + where + ": " + msg);
  }
  H5::Attribute attr(const H5::H5Object& obj, const std::string& where, const char* name) const {
    if (!obj.attrExists(name)) fail(where, std::string("missing attribute ") + name);
    return obj.openAttribute(name);
  }
  std::string get_string(const H5::H5Object& obj, const std::string& where, const char* name) const {
    H5::Attribute a = attr(obj, where, name);
    if (a.getTypeClass() != H5T_STRING) fail(where, std::string("attribute ") + name + " is not a string");
    std::string v;
    a.read(a.getStrType(), v);
    return v;
  }
  double get_double(const H5::H5Object& obj, const std::string& where, const char* name) const {
    H5::Attribute a = attr(obj, where, name);
    if (a.getTypeClass() != H5T_FLOAT && a.getTypeClass() != H5T_INTEGER)
      fail(where, std::string("attribute ") + name + " is not a number");
    if (a.getSpace().getSimpleExtentNpoints() != 1) fail(where, std::string("attribute ") + name + " is not a scalar");
    double v;
    a.read(H5::PredType::NATIVE_DOUBLE, &v);
    return v;
  }
  int get_int(const H5::H5Object& obj, const std::string& where, const char* name) const {
    H5::Attribute a = attr(obj, where, name);
    if (a.getTypeClass() != H5T_INTEGER) fail(where, std::string("attribute ") + name + " is not an integer");
    if (a.getSpace().getSimpleExtentNpoints() != 1) fail(where, std::string("attribute ") + name + " is not a scalar");
    int v;
    a.read(H5::PredType::NATIVE_INT, &v);
    return v;
  }
  // Dataset `name` of group g with the expected shape (empty: 1D of any length);
  // returns its data.
  template <class T>
  std::vector<T> get_dataset(const H5::Group& g, const std::string& gname, const char* name,
                             std::vector<hsize_t> expect) const {
    const std::string where = gname + "/" + name;
    if (!g.nameExists(name)) fail(where, "missing dataset");
    H5::DataSet ds = g.openDataSet(name);
    const H5T_class_t cls = ds.getTypeClass();
    if (std::is_same_v<T, int> ? cls != H5T_INTEGER : (cls != H5T_FLOAT && cls != H5T_INTEGER))
      fail(where, std::is_same_v<T, int> ? "is not an integer dataset" : "is not a numeric dataset");
    const H5::DataSpace sp = ds.getSpace();
    const int rank = sp.getSimpleExtentNdims();
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank > 0 ? rank : 0));
    if (rank > 0) sp.getSimpleExtentDims(dims.data());
    auto shape = [](const std::vector<hsize_t>& d) {
      std::string s;
      for (std::size_t i = 0; i < d.size(); ++i) s += (i ? " x " : "") + std::to_string(d[i]);
      return d.empty() ? std::string("scalar") : s;
    };
    if (expect.empty()) {  // 1D of any length
      if (rank != 1) fail(where, "has shape " + shape(dims) + ", expected a 1D array");
    } else if (dims != expect) {
      fail(where, "has shape " + shape(dims) + ", expected " + shape(expect) + " (ratio x " + "x grid)");
    }
    std::vector<T> v(static_cast<std::size_t>(sp.getSimpleExtentNpoints()));
    ds.read(v.data(), std::is_same_v<T, int> ? H5::PredType::NATIVE_INT : H5::PredType::NATIVE_DOUBLE);
    return v;
  }
};

LawSet read_all(const Reader& rd, const H5::H5File& f, std::string& where) {
  LawSet s;
  where = "root attributes";
  const std::string format = rd.get_string(f, "/", "format");
  if (format != kFormat)
    rd.fail("attribute /format", "is \"" + format + "\", expected \"" + kFormat + "\" (not a segflux law file)");
  const int version = rd.get_int(f, "/", "format_version");
  if (version != kFormatVersion)
    rd.fail("attribute /format_version",
            "is " + std::to_string(version) + ", this reader understands " + std::to_string(kFormatVersion));
  s.provisional = rd.get_int(f, "/", "provisional") != 0;
  s.provisional_parts = rd.get_string(f, "/", "provisional_parts");
  s.provenance.source = rd.get_string(f, "/", "provenance_source");
  s.provenance.command = rd.get_string(f, "/", "provenance_command");
  s.provenance.version = rd.get_string(f, "/", "provenance_version");
  s.provenance.date = rd.get_string(f, "/", "provenance_date");

  where = "/rheology";
  if (!f.nameExists("rheology")) rd.fail("/rheology", "missing group");
  H5::Group r = f.openGroup("rheology");
  Rheology& h = s.rheology;
  try {
    h.form = rheology_form_from_string(rd.get_string(r, "/rheology", "form"));
  } catch (const std::invalid_argument& e) {
    rd.fail("/rheology attribute form", e.what());
  }
  const std::pair<const char*, double*> params[] = {
      {"mu_c", &h.mu_c},         {"b", &h.b},         {"mu_2", &h.mu_2},         {"I_0", &h.I_0},
      {"phi_c", &h.phi_c},       {"a_phi", &h.a_phi}, {"mu_c_err", &h.mu_c_err}, {"b_err", &h.b_err},
      {"mu_2_err", &h.mu_2_err}, {"I_0_err", &h.I_0_err}, {"phi_c_err", &h.phi_c_err}, {"a_phi_err", &h.a_phi_err}};
  for (const auto& [k, p] : params) *p = rd.get_double(r, "/rheology", k);
  try {
    h.validate();
  } catch (const std::invalid_argument& e) {
    rd.fail("/rheology", e.what());
  }

  for (const char* name : kTableNames) {
    if (!f.nameExists(name)) continue;  // absent group: absent table
    const std::string gname = std::string("/") + name;
    where = gname;
    H5::Group g = f.openGroup(name);
    std::vector<double> x = rd.get_dataset<double>(g, gname, "x", {});
    std::vector<double> ratio = rd.get_dataset<double>(g, gname, "ratio", {});
    if (ratio.empty()) rd.fail(gname + "/ratio", "is empty: a table needs at least one size-ratio row");
    const std::vector<hsize_t> shape = {ratio.size(), x.size()};
    std::vector<double> value = rd.get_dataset<double>(g, gname, "value", shape);
    std::vector<double> err = rd.get_dataset<double>(g, gname, "stderr", shape);
    std::vector<int> count = rd.get_dataset<int>(g, gname, "count", shape);
    const std::string x_name = rd.get_string(g, gname, "x_name");
    RatioInterpolation ri{};
    try {
      ri = ratio_interpolation_from_string(rd.get_string(g, gname, "ratio_interpolation"));
    } catch (const std::invalid_argument& e) {
      rd.fail(gname + " attribute ratio_interpolation", e.what());
    }
    const bool independent = rd.get_int(g, gname, "ratio_independent") != 0;
    try {
      table_slot(s, name) = Table(name, x_name, std::move(x), std::move(ratio), std::move(value), std::move(err),
                                  std::move(count), ri, independent);
      // What the law means: the drag xi = C_d mu P / gammadot divides the net force
      // (w = F_net / xi), so C_d <= 0 gives an infinite or reversed velocity; D = a gammadot d^2 is a
      // diffusivity, so a <= 0 is no diffusion or anti-diffusion. F and G take any sign.
      const std::string table_name = name;
      if (table_name == "drag")
        table_slot(s, name)->require_positive("the drag coefficient C_d must be > 0 (w = F_net / (C_d mu P / "
                                              "gammadot) would be infinite or reversed)");
      if (table_name == "diffusivity")
        table_slot(s, name)->require_positive("the diffusivity coefficient a must be > 0 (D = a gammadot d^2)");
    } catch (const std::invalid_argument& e) {
      rd.fail(gname, e.what());
    }
  }
  return s;
}

}  // namespace

LawSet read_law_file(const std::string& path) {
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  H5::Exception::dontPrint();
  if (!std::filesystem::exists(path)) throw std::runtime_error("law file " + path + ": no such file");
  std::string where = "opening the file";
  try {
    const H5::H5File f(path, H5F_ACC_RDONLY);
    return read_all(Reader{path}, f, where);
  } catch (const H5::Exception& e) {
    throw std::runtime_error("law file " + path + ": " + where + ": HDF5 error in " + e.getFuncName() + ": " +
                             e.getDetailMsg());
  }
}

LawSet read_law_image(const void* data, std::size_t size, const std::string& name) {
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  H5::Exception::dontPrint();
  std::string where = "opening the in-memory image";
  try {
    // the core driver over a read-only copy of the image: no file is touched
    H5::FileAccPropList fapl;
    fapl.setCore(size > 0 ? size : 1, false);
    if (H5Pset_file_image(fapl.getId(), const_cast<void*>(data), size) < 0)
      throw std::runtime_error("law image " + name + ": H5Pset_file_image failed (" + std::to_string(size) + " bytes)");
    const H5::H5File f(name, H5F_ACC_RDONLY, H5::FileCreatPropList::DEFAULT, fapl);
    return read_all(Reader{name}, f, where);
  } catch (const H5::Exception& e) {
    throw std::runtime_error("law image " + name + ": " + where + ": HDF5 error in " + e.getFuncName() + ": " +
                             e.getDetailMsg());
  }
}

void write_law_file(const std::string& path, const LawSet& laws) {
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  H5::Exception::dontPrint();
  const std::string tmp = path + ".tmp";
  std::string where = "creating " + tmp;
  try {
    write_all(tmp, laws, where);
    where = "renaming " + tmp;
    std::filesystem::rename(tmp, path);
  } catch (const H5::Exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("law file " + path + ": " + where + ": HDF5 error in " + e.getFuncName() + ": " +
                             e.getDetailMsg());
  } catch (const std::filesystem::filesystem_error& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("law file " + path + ": " + where + ": " + e.what());
  }
}

}  // namespace segflux::laws
