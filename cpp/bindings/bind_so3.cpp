#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/math/so3.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {
namespace {

// Quaternions are [w x y z] (MuJoCo's order, the poses' tail); a (k,) argument is one value,
// an (n, k) argument n of them (the result then has n rows).

// Rows of `a` as (n, k): n = 1 for a (k,) array; ParameterError naming the function otherwise.
py::ssize_t rows_of(const Array& a, py::ssize_t k, const char* where, const char* name) {
  if (a.ndim() == 1 && a.shape(0) == k) return 1;
  if (a.ndim() == 2 && a.shape(1) == k) return a.shape(0);
  throw ParameterError(std::string("so3.") + where + ": " + name + " must have shape (" +
                       std::to_string(k) + ",) or (n, " + std::to_string(k) + "), got " + shape_of(a));
}

Quaternion quaternion_at(const Array& a, py::ssize_t row) {
  const double* q = a.data() + 4 * row;
  return Quaternion(q[0], q[1], q[2], q[3]);
}

Vector3 vector_at(const Array& a, py::ssize_t row) {
  return Eigen::Map<const Vector3>(a.data() + 3 * row);
}

Quaternion single_quaternion(const Array& a, const char* where, const char* name) {
  const Eigen::Vector4d q = vector_arg<4>(a, (std::string("so3.") + where).c_str(), name);
  return Quaternion(q[0], q[1], q[2], q[3]);
}

void put(double* out, const Quaternion& q) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

// An (n, k) result, or (k,) when the input was one value.
py::array_t<double> result(py::ssize_t n, py::ssize_t k, bool single) {
  return single ? py::array_t<double>({k}) : py::array_t<double>({n, k});
}

// f(row) -> Quaternion for every row of a (k,) / (n, k) argument.
template <class F>
py::array_t<double> quaternions(const Array& a, py::ssize_t k, const char* where, const char* name, F f) {
  const py::ssize_t n = rows_of(a, k, where, name);
  py::array_t<double> out = result(n, 4, a.ndim() == 1);
  double* data = out.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) put(data + 4 * i, f(i));
  return out;
}

template <class F>
py::array_t<double> vectors(const Array& a, py::ssize_t k, const char* where, const char* name, F f) {
  const py::ssize_t n = rows_of(a, k, where, name);
  py::array_t<double> out = result(n, 3, a.ndim() == 1);
  double* data = out.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) Eigen::Map<Vector3>(data + 3 * i) = f(i);
  return out;
}

// Rows of two arguments that broadcast: equal, or one of them a single value.
py::ssize_t paired_rows(const Array& a, const Array& b, py::ssize_t ka, py::ssize_t kb, const char* where,
                        const char* name_a, const char* name_b) {
  const py::ssize_t na = rows_of(a, ka, where, name_a), nb = rows_of(b, kb, where, name_b);
  if (a.ndim() == 2 && b.ndim() == 2 && na != nb) {
    throw ParameterError(std::string("so3.") + where + ": " + name_a + " and " + name_b +
                         " must have the same number of rows, got " + shape_of(a) + " and " + shape_of(b));
  }
  return a.ndim() == 2 ? na : nb;
}

}  // namespace

void bind_so3(py::module_& m) {
  py::module_ so3 = m.def_submodule(
      "so3",
      "SO(3) on unit quaternions [w x y z] (C++ math/so3.hpp), one value (4,) or n of them (n, 4); "
      "rotation vectors (3,) / (n, 3) are axis * angle [rad]. Results are new arrays.");
  so3.def(
      "multiply",
      [](const Array& a, const Array& b) {
        const py::ssize_t n = paired_rows(a, b, 4, 4, "multiply", "a", "b");
        py::array_t<double> out = result(n, 4, a.ndim() == 1 && b.ndim() == 1);
        for (py::ssize_t i = 0; i < n; ++i) {
          put(out.mutable_data() + 4 * i,
              quaternion_at(a, a.ndim() == 2 ? i : 0) * quaternion_at(b, b.ndim() == 2 ? i : 0));
        }
        return out;
      },
      py::arg("a"), py::arg("b"), "Hamilton product a * b (rotation b first, then a).");
  so3.def(
      "conjugate",
      [](const Array& q) {
        return quaternions(q, 4, "conjugate", "q", [&](py::ssize_t i) { return quaternion_at(q, i).conjugate(); });
      },
      py::arg("q"), "[w -x -y -z]: the inverse rotation of a unit quaternion.");
  so3.def(
      "rotate",
      [](const Array& q, const Array& v) {
        const py::ssize_t n = paired_rows(q, v, 4, 3, "rotate", "q", "v");
        py::array_t<double> out = result(n, 3, q.ndim() == 1 && v.ndim() == 1);
        for (py::ssize_t i = 0; i < n; ++i) {
          Eigen::Map<Vector3>(out.mutable_data() + 3 * i) =
              quaternion_at(q, q.ndim() == 2 ? i : 0).normalized() * vector_at(v, v.ndim() == 2 ? i : 0);
        }
        return out;
      },
      py::arg("q"), py::arg("v"), "The vector v (3,) rotated by q (normalised first).");
  so3.def(
      "log",
      [](const Array& q) {
        return vectors(q, 4, "log", "q", [&](py::ssize_t i) { return log_so3(quaternion_at(q, i)); });
      },
      py::arg("q"), "Rotation vector (angle in [0, pi], shortest arc: q and -q give the same) [rad].");
  so3.def(
      "exp",
      [](const Array& v) {
        return quaternions(v, 3, "exp", "rotation_vector", [&](py::ssize_t i) { return exp_so3(vector_at(v, i)); });
      },
      py::arg("rotation_vector"), "Unit quaternion of a rotation vector (axis * angle [rad]).");
  so3.def(
      "from_matrix",
      [](const Array& R) {
        const bool single = R.ndim() == 2;
        if (!((R.ndim() == 2 || R.ndim() == 3) && R.shape(R.ndim() - 2) == 3 && R.shape(R.ndim() - 1) == 3)) {
          throw ParameterError("so3.from_matrix: R must have shape (3, 3) or (n, 3, 3), got " + shape_of(R));
        }
        const py::ssize_t n = single ? 1 : R.shape(0);
        py::array_t<double> out = result(n, 4, single);
        using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
        for (py::ssize_t i = 0; i < n; ++i) {
          put(out.mutable_data() + 4 * i, quaternion_from_matrix(Eigen::Map<const RowMatrix3>(R.data() + 9 * i)));
        }
        return out;
      },
      py::arg("R"),
      "Unit quaternion of a rotation matrix (3, 3) or of each of (n, 3, 3), by Shepperd's method "
      "(SciPy's arithmetic): the largest component positive, w may be negative.");
  so3.def(
      "to_matrix",
      [](const Array& q) {
        const py::ssize_t n = rows_of(q, 4, "to_matrix", "q");
        py::array_t<double> out = q.ndim() == 1 ? py::array_t<double>({3, 3}) : py::array_t<double>({n, py::ssize_t{3}, py::ssize_t{3}});
        using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
        for (py::ssize_t i = 0; i < n; ++i) {
          const Quaternion qi = quaternion_at(q, i);
          if (!(qi.norm() > 0.0)) {
            throw ParameterError("so3.to_matrix: q must be a non-zero quaternion, got row " + std::to_string(i) +
                                 " = [" + std::to_string(qi.w()) + ", " + std::to_string(qi.x()) + ", " +
                                 std::to_string(qi.y()) + ", " + std::to_string(qi.z()) + "]");
          }
          Eigen::Map<RowMatrix3>(out.mutable_data() + 9 * i) = rotation_matrix(qi);
        }
        return out;
      },
      py::arg("q"), "Rotation matrix (3, 3), or (n, 3, 3), of q (normalised first).");
  so3.def(
      "orientation_error",
      [](const Array& q, const Array& q_d) {
        return orientation_error(single_quaternion(q, "orientation_error", "q"),
                                 single_quaternion(q_d, "orientation_error", "q_d"));
      },
      py::arg("q"), py::arg("q_d"), "e_r = log(q * q_d^-1) (3,) in the base frame [rad], q, q_d (4,).");
  so3.def(
      "slerp",
      [](const Array& q0, const Array& q1, double s) {
        py::array_t<double> out({py::ssize_t{4}});
        put(out.mutable_data(), slerp(single_quaternion(q0, "slerp", "q0"), single_quaternion(q1, "slerp", "q1"), s));
        return out;
      },
      py::arg("q0"), py::arg("q1"), py::arg("s"),
      "Spherical linear interpolation from q0 (s = 0) to q1 (s = 1) along the shortest arc, q0, q1 (4,).");
}

}  // namespace dlomimic::bindings
