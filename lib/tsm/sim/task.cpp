#include "tsm/sim/task.hpp"

#include "tsm/io/document.hpp"
#include "tsm/io/errors.hpp"
#include "tsm/sim/paper_synthetic.hpp"

namespace tsm {

std::unique_ptr<SimulatedTask> load_task(const std::string& path) {
  const Document doc = load_document(path);
  const Node root = Node::root(doc);
  require_format(root, "tsm-task", 1);
  const Node type = root.at("task");
  const std::string name = type.string();
  if (name == "paper-synthetic") return std::make_unique<PaperSyntheticTask>(PaperSyntheticTask::from_node(root));
  type.fail("unknown task type \"" + name + "\", expected paper-synthetic");
}

}  // namespace tsm
