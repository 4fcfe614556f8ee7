// Load a BehaviorTree.CPP v4 XML with stub nodes registered from a node list (kind, ID, ports),
// tick it to the end, print each tick with its port values, then the tree's status.
// Conditions answer from states: line k of the states file holds the facts true after k actions.
#include <behaviortree_cpp/bt_factory.h>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

int main(int argc, char** argv) {
  if (argc != 4) { std::cerr << "usage: harness tree.xml nodes.txt states.txt\n"; return 2; }
  std::vector<std::set<std::string>> states;
  { std::ifstream in(argv[3]); std::string line;
    while (std::getline(in, line)) { std::set<std::string> s; std::stringstream ss(line); std::string f;
      while (std::getline(ss, f, ';')) if (!f.empty()) s.insert(f); states.push_back(s); } }
  size_t done = 0;
  BT::BehaviorTreeFactory factory;
  std::ifstream nodes(argv[2]); std::string line;
  while (std::getline(nodes, line)) {
    std::stringstream ss(line); std::string kind, id, port; ss >> kind >> id;
    std::vector<std::string> ports; BT::PortsList list;
    while (ss >> port) { ports.push_back(port); list.insert(BT::InputPort<std::string>(port)); }
    auto values = [ports](BT::TreeNode& node) {
      std::string out;
      for (const auto& p : ports) { auto v = node.getInput<std::string>(p); if (!v) throw BT::RuntimeError(v.error()); out += " " + p + "=" + v.value(); }
      return out; };
    if (kind == "Action") {
      factory.registerSimpleAction(id, [&done, values](BT::TreeNode& node) {
        std::cout << "action " << node.registrationName() << " [" << node.name() << "]" << values(node) << "\n";
        ++done; return BT::NodeStatus::SUCCESS; }, list);
    } else {
      factory.registerSimpleCondition(id, [&done, &states, values, id](BT::TreeNode& node) {
        std::string args = values(node);
        std::cout << "condition " << id << args << "\n";
        if (id == "PddlCondition") return BT::NodeStatus::SUCCESS;
        std::string fact = id.substr(6);  // drop "Holds_"
        std::stringstream vs(args); std::string kv;
        while (vs >> kv) fact += " " + kv.substr(kv.find('=') + 1);
        return states.at(done).count(fact) ? BT::NodeStatus::SUCCESS : BT::NodeStatus::FAILURE; }, list);
    }
  }
  try {
    auto tree = factory.createTreeFromFile(argv[1]);
    auto status = tree.tickWhileRunning();
    std::cout << "status " << BT::toStr(status) << "\n";
    return status == BT::NodeStatus::SUCCESS ? 0 : 1;
  } catch (const std::exception& e) { std::cout << "error " << e.what() << "\n"; return 3; }
}
