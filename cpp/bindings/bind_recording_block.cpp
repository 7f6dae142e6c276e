#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/robot/recorded_streams.hpp"
#include "dlomimic/teleop/recording_block.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

py::dict block_dict(const RecordingBlock& block) {
  const Eigen::Index n = block.size();
  py::dict out;
  for (int i = 0; i < block.stream_count(); ++i) {
    const RecordingBlock::Stream& rows = block.stream(i);
    if (block.spec(i).columns == 0) {
      out[py::str(block.spec(i).name)] = Eigen::VectorXd(rows.col(0).head(n));
    } else {
      out[py::str(block.spec(i).name)] = RecordingBlock::Stream(rows.topRows(n));
    }
  }
  return out;
}

void bind_recording_block(py::module_& m) {
  m.def(
      "recording_streams",
      [](bool execution) {
        py::list out;
        auto add = [&out](const StreamSpec& spec) {
          out.append(py::make_tuple(spec.name, spec.columns == 0 ? py::object(py::none()) : py::int_(spec.columns),
                                    spec.unit));
        };
        for (const StreamSpec& spec : kRecordedStreams) add(spec);
        if (execution) add(kStepStream);
        return out;
      },
      py::arg("execution") = false,
      "The recorded 1 kHz streams of the demonstration schema, as the C++ recorder writes them: a "
      "list of (name, columns, unit), columns None for a (T,) series. execution=True adds the "
      "execution's 'step' (the index of the combined state) after them.");
}

}  // namespace dlomimic::bindings
