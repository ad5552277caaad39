#pragma once

// The observation of a whole swarm as numpy arrays, and the commands back: shared by the Python
// module's Simulator and by `py:` controllers inside autogdm bench (docs/python.md).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <span>
#include <string>

#include "controller.hpp"

namespace autogdm::python {
namespace py = pybind11;

// Keys (n agents, m = n - 1 neighbour slots):
//   t (n,) seconds; crashed (n,) bool; position, velocity (n, 2) odometry frame; laser (n, 4) body
//   +x, +y, -x, -y; gas (n,); has_wind bool; wind (n, 2) body frame (zeros without anemometer);
//   neighbours (n, m, 4) rows [id, x, y, gas] in the agent's frame, NaN rows past
//   neighbour_count (n,).
class ObservationArrays {
 public:
  ObservationArrays(int agents, bool has_wind)
      : n_(agents),
        t_(py::array_t<double>({agents})),
        crashed_(py::array_t<bool>({agents})),
        position_(py::array_t<double>({agents, 2})),
        velocity_(py::array_t<double>({agents, 2})),
        laser_(py::array_t<double>({agents, 4})),
        gas_(py::array_t<double>({agents})),
        wind_(py::array_t<double>({agents, 2})),
        neighbours_(py::array_t<double>({agents, std::max(0, agents - 1), 4})),
        count_(py::array_t<int32_t>({agents})) {
    dict_["t"] = t_;
    dict_["crashed"] = crashed_;
    dict_["position"] = position_;
    dict_["velocity"] = velocity_;
    dict_["laser"] = laser_;
    dict_["gas"] = gas_;
    dict_["has_wind"] = py::bool_(has_wind);
    dict_["wind"] = wind_;
    dict_["neighbours"] = neighbours_;
    dict_["neighbour_count"] = count_;
  }

  // Writes the step's observations into the arrays (the same arrays every step).
  void fill(std::span<const Observation> obs) {
    auto t = t_.mutable_unchecked<1>();
    auto crashed = crashed_.mutable_unchecked<1>();
    auto pos = position_.mutable_unchecked<2>();
    auto vel = velocity_.mutable_unchecked<2>();
    auto laser = laser_.mutable_unchecked<2>();
    auto gas = gas_.mutable_unchecked<1>();
    auto wind = wind_.mutable_unchecked<2>();
    auto nb = neighbours_.mutable_unchecked<3>();
    auto count = count_.mutable_unchecked<1>();
    const int slots = std::max(0, n_ - 1);
    for (int a = 0; a < n_; ++a) {
      const Observation& o = obs[size_t(a)];
      t(a) = o.t;
      crashed(a) = o.crashed;
      pos(a, 0) = o.position.x;
      pos(a, 1) = o.position.y;
      vel(a, 0) = o.velocity.x;
      vel(a, 1) = o.velocity.y;
      for (int k = 0; k < 4; ++k) laser(a, k) = o.laser[size_t(k)];
      gas(a) = o.gas;
      wind(a, 0) = o.has_wind ? o.wind.x : 0.0;
      wind(a, 1) = o.has_wind ? o.wind.y : 0.0;
      int m = std::min(slots, int(o.neighbours.size()));
      count(a) = m;
      for (int s = 0; s < slots; ++s) {
        if (s < m) {
          const Neighbour& x = o.neighbours[size_t(s)];
          nb(a, s, 0) = x.id;
          nb(a, s, 1) = x.position.x;
          nb(a, s, 2) = x.position.y;
          nb(a, s, 3) = x.gas;
        } else {
          for (int c = 0; c < 4; ++c) nb(a, s, c) = NAN;
        }
      }
    }
  }

  const py::dict& dict() const { return dict_; }

  // Fresh arrays holding the current values, for callers that keep observations.
  py::dict copy() const {
    py::dict d;
    for (auto item : dict_) {
      py::handle value = item.second;
      if (py::isinstance<py::array>(value))
        d[item.first] = py::reinterpret_borrow<py::array>(value).attr("copy")();
      else
        d[item.first] = value;
    }
    return d;
  }

 private:
  int n_;
  py::array_t<double> t_;
  py::array_t<bool> crashed_;
  py::array_t<double> position_, velocity_, laser_, gas_, wind_, neighbours_;
  py::array_t<int32_t> count_;
  py::dict dict_;
};

// What a controller's begin() gets: the exec: begin message's fields, and each agent's start in
// the arena's frame (x, y, yaw).
inline py::dict run_info_dict(const RunInfo& info) {
  py::dict d;
  d["protocol"] = 1;
  d["agents"] = info.agents;
  d["dt"] = info.dt;
  d["speed"] = info.speed;
  d["run_length"] = info.run_length;
  d["laser_range"] = info.laser_range;
  d["seed"] = py::int_(info.seed);
  d["has_wind"] = info.has_wind;
  d["arena_half_size"] = py::make_tuple(info.arena_half_size.x, info.arena_half_size.y);
  py::list starts;
  for (const ArenaPose& p : info.starts)
    starts.append(py::make_tuple(p.position.x, p.position.y, p.yaw));
  d["starts"] = starts;
  return d;
}

// The shape of an answer, for messages: "(3, 2)", "a float", ...
inline std::string describe_answer(py::handle answer) {
  if (py::isinstance<py::array>(answer)) {
    py::array a = py::reinterpret_borrow<py::array>(answer);
    std::string s = "an array of shape (";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
    return s + (a.ndim() == 1 ? ",)" : ")");
  }
  return "a " + std::string(py::str(py::type::handle_of(answer).attr("__name__")));
}

// Reads one (vx, vy) per agent from anything numpy turns into an (n, 2) float array. Throws
// ControllerFailure naming `who` and what was wrong; non-finite values are passed on (the
// simulator fails the run naming the agent and time, as for every controller kind).
inline void read_commands(py::handle answer, std::span<Command> out, const std::string& who) {
  // Fast path: a list or tuple of n pairs of Python numbers, read without numpy.
  PyObject* seq = answer.ptr();
  const Py_ssize_t count = Py_ssize_t(out.size());
  if ((PyList_Check(seq) || PyTuple_Check(seq)) && PySequence_Fast_GET_SIZE(seq) == count) {
    bool plain = true;
    for (Py_ssize_t i = 0; i < count && plain; ++i) {
      PyObject* pair = PySequence_Fast_GET_ITEM(seq, i);
      if (!(PyList_Check(pair) || PyTuple_Check(pair)) || PySequence_Fast_GET_SIZE(pair) != 2) {
        plain = false;
        break;
      }
      PyObject* x = PySequence_Fast_GET_ITEM(pair, 0);
      PyObject* y = PySequence_Fast_GET_ITEM(pair, 1);
      if (!PyFloat_Check(x) || !PyFloat_Check(y)) {
        plain = false;
        break;
      }
      out[size_t(i)].velocity = {PyFloat_AS_DOUBLE(x), PyFloat_AS_DOUBLE(y)};
    }
    if (plain) return;
  }
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(answer);
  } catch (const py::error_already_set&) {
    a = {};
  }
  if (!a) {
    PyErr_Clear();
    throw ControllerFailure(who + " returned " + describe_answer(answer) +
                            ", not numbers: expected an (agents, 2) array of [vx, vy]");
  }
  const py::ssize_t n = py::ssize_t(out.size());
  if (a.ndim() != 2 || a.shape(0) != n || a.shape(1) != 2)
    throw ControllerFailure(who + " returned " + describe_answer(a) + " for " + std::to_string(n) +
                            " agents: expected shape (" + std::to_string(n) +
                            ", 2), [vx, vy] each");
  const double* v = a.data();
  for (py::ssize_t i = 0; i < n; ++i) out[size_t(i)].velocity = {v[2 * i], v[2 * i + 1]};
}

}  // namespace autogdm::python
