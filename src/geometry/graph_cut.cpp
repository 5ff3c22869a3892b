// Alpha-expansion (Boykov, Veksler, Zabih 2001) with the expansion graph of Kolmogorov and
// Zabih (2004), and two Boykov-Kolmogorov max-flow solvers (Boykov and Kolmogorov 2004):
// cefm's own on contiguous arrays and Boost.Graph's.
#include "geometry/graph_cut.h"

// GCC 12 reports a false maybe-uninitialized inside Boost.Graph's edge iterator (a
// boost::optional); the suppression covers only the Boost headers and boost_max_flow.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>

namespace cefm {
namespace {

// Boykov-Kolmogorov max flow: two search trees grown from the source and the sink, paths
// augmented where they touch, orphans re-attached (adoption) or freed. Nodes and arcs live in
// contiguous arrays (arcs in CSR rows by tail); the topology is set once and capacities reset
// for every solve, which is what alpha-expansion needs.
class BkSolver {
 public:
  void set_topology(int32_t num_nodes, const std::vector<std::array<int32_t, 2>>& arcs) {
    n_ = num_nodes;
    first_.assign(static_cast<size_t>(n_) + 1, 0);
    for (const auto& a : arcs) {
      ++first_[static_cast<size_t>(a[0]) + 1];
      ++first_[static_cast<size_t>(a[1]) + 1];
    }
    for (int32_t i = 0; i < n_; ++i) first_[i + 1] += first_[i];
    const size_t m = 2 * arcs.size();
    head_.assign(m, 0);
    sister_.assign(m, 0);
    rcap_.assign(m, 0.0);
    forward_.assign(arcs.size(), 0);
    std::vector<int32_t> fill(first_.begin(), first_.end() - 1);
    for (size_t e = 0; e < arcs.size(); ++e) {
      const int32_t u = arcs[e][0], v = arcs[e][1];
      const int32_t uv = fill[static_cast<size_t>(u)]++;
      const int32_t vu = fill[static_cast<size_t>(v)]++;
      head_[uv] = v;
      head_[vu] = u;
      sister_[uv] = vu;
      sister_[vu] = uv;
      forward_[e] = uv;
    }
    tr_cap_.assign(static_cast<size_t>(n_), 0.0);
    parent_.assign(static_cast<size_t>(n_), kNone);
    is_sink_.assign(static_cast<size_t>(n_), 0);
    ts_.assign(static_cast<size_t>(n_), 0);
    dist_.assign(static_cast<size_t>(n_), 0);
    next_.assign(static_cast<size_t>(n_), -1);
  }

  // Capacity of arc e (as given to set_topology) u->v and v->u.
  void set_arc(size_t e, double cap, double reverse_cap) {
    const int32_t a = forward_[e];
    rcap_[a] = cap;
    rcap_[sister_[a]] = reverse_cap;
  }

  // Solves with terminal capacities source[i] (s->i) and sink[i] (i->t); arc capacities as
  // set by set_arc. Returns the flow value.
  double solve(const double* source, const double* sink) {
    flow_ = 0.0;
    time_ = 0;
    queue_first_ = queue_last_ = -1;
    orphans_.clear();
    for (int32_t i = 0; i < n_; ++i) {
      const double s = source[i], t = sink[i];
      flow_ += std::min(s, t);
      tr_cap_[i] = s - t;
      next_[i] = -1;
      ts_[i] = 0;
      if (tr_cap_[i] != 0.0) {
        is_sink_[i] = tr_cap_[i] < 0.0 ? 1 : 0;
        parent_[i] = kTerminal;
        dist_[i] = 1;
        activate(i);
      } else {
        is_sink_[i] = 0;
        parent_[i] = kNone;
      }
    }
    int32_t current = -1;
    while (true) {
      int32_t i = current;
      if (i >= 0) {
        next_[i] = -1;
        if (parent_[i] == kNone) i = -1;
      }
      if (i < 0) {
        i = pop_active();
        if (i < 0) break;
      }
      const int32_t middle = grow(i);
      ++time_;
      if (middle >= 0) {
        next_[i] = i;  // keep i: it is processed again before the queue
        current = i;
        augment(middle);
        adopt();
      } else {
        current = -1;
      }
    }
    return flow_;
  }

  // 1 where node i is outside the source tree (not reachable from the source).
  bool sink_side(int32_t i) const { return parent_[i] == kNone || is_sink_[i] != 0; }

 private:
  static constexpr int32_t kNone = -1;
  static constexpr int32_t kTerminal = -2;
  static constexpr int32_t kOrphan = -3;
  static constexpr int64_t kInfiniteDist = std::numeric_limits<int64_t>::max();

  void activate(int32_t i) {
    if (next_[i] != -1) return;
    if (queue_last_ >= 0) {
      next_[queue_last_] = i;
    } else {
      queue_first_ = i;
    }
    queue_last_ = i;
    next_[i] = i;  // the last element points to itself
  }

  int32_t pop_active() {
    while (queue_first_ >= 0) {
      const int32_t i = queue_first_;
      queue_first_ = next_[i] == i ? -1 : next_[i];
      if (queue_first_ < 0) queue_last_ = -1;
      next_[i] = -1;
      if (parent_[i] != kNone) return i;
    }
    return -1;
  }

  // Grows the tree of active node i by one layer; returns the arc (from the source tree to
  // the sink tree) where the trees meet, or -1.
  int32_t grow(int32_t i) {
    const bool sink_tree = is_sink_[i] != 0;
    for (int32_t a = first_[i]; a < first_[i + 1]; ++a) {
      // Residual capacity in the tree's direction: away from the source, toward the sink.
      const double cap = sink_tree ? rcap_[sister_[a]] : rcap_[a];
      if (!(cap > 0.0)) continue;
      const int32_t j = head_[a];
      if (parent_[j] == kNone) {
        is_sink_[j] = sink_tree ? 1 : 0;
        parent_[j] = sister_[a];
        ts_[j] = ts_[i];
        dist_[j] = dist_[i] + 1;
        activate(j);
      } else if ((is_sink_[j] != 0) != sink_tree) {
        return sink_tree ? sister_[a] : a;
      } else if (ts_[j] <= ts_[i] && dist_[j] > dist_[i]) {
        // A shorter path to the terminal (the distance heuristic of BK 2004, Sec. 3.4).
        parent_[j] = sister_[a];
        ts_[j] = ts_[i];
        dist_[j] = dist_[i] + 1;
      }
    }
    return -1;
  }

  void make_orphan(int32_t i) {
    parent_[i] = kOrphan;
    orphans_.push_front(i);
  }

  // Augments along source -> ... -> tail(middle) -> head(middle) -> ... -> sink.
  void augment(int32_t middle) {
    const int32_t tail = head_[sister_[middle]];
    double b = rcap_[middle];
    int32_t k = tail;
    for (int32_t pa = parent_[k]; pa != kTerminal; pa = parent_[k]) {
      b = std::min(b, rcap_[sister_[pa]]);
      k = head_[pa];
    }
    b = std::min(b, tr_cap_[k]);
    k = head_[middle];
    for (int32_t pa = parent_[k]; pa != kTerminal; pa = parent_[k]) {
      b = std::min(b, rcap_[pa]);
      k = head_[pa];
    }
    b = std::min(b, -tr_cap_[k]);

    rcap_[sister_[middle]] += b;
    rcap_[middle] -= b;
    k = tail;
    for (int32_t pa = parent_[k]; pa != kTerminal; pa = parent_[k]) {
      rcap_[pa] += b;
      rcap_[sister_[pa]] -= b;
      const int32_t up = head_[pa];
      if (rcap_[sister_[pa]] == 0.0) make_orphan(k);
      k = up;
    }
    tr_cap_[k] -= b;
    if (tr_cap_[k] == 0.0) make_orphan(k);
    k = head_[middle];
    for (int32_t pa = parent_[k]; pa != kTerminal; pa = parent_[k]) {
      rcap_[sister_[pa]] += b;
      rcap_[pa] -= b;
      const int32_t up = head_[pa];
      if (rcap_[pa] == 0.0) make_orphan(k);
      k = up;
    }
    tr_cap_[k] += b;
    if (tr_cap_[k] == 0.0) make_orphan(k);
    flow_ += b;
  }

  // Distance of j to its terminal if its path is intact (no orphan on it), else infinite;
  // marks the nodes on the path with the current time (BK 2004, Sec. 3.2, adoption).
  int64_t origin_distance(int32_t j) {
    int64_t d = 0;
    int32_t k = j;
    while (true) {
      if (ts_[k] == time_) {
        d += dist_[k];
        break;
      }
      const int32_t pa = parent_[k];
      ++d;
      if (pa == kTerminal) {
        ts_[k] = time_;
        dist_[k] = 1;
        break;
      }
      if (pa == kOrphan) return kInfiniteDist;
      k = head_[pa];
    }
    int64_t dd = d;
    for (k = j; ts_[k] != time_; k = head_[parent_[k]]) {
      ts_[k] = time_;
      dist_[k] = dd--;
    }
    return d;
  }

  void adopt() {
    while (!orphans_.empty()) {
      const int32_t i = orphans_.front();
      orphans_.pop_front();
      const bool sink_tree = is_sink_[i] != 0;
      int32_t best = -1;
      int64_t best_d = kInfiniteDist;
      for (int32_t a = first_[i]; a < first_[i + 1]; ++a) {
        // A parent j must be able to send flow to i (source tree) or take flow from i (sink).
        const double cap = sink_tree ? rcap_[a] : rcap_[sister_[a]];
        if (!(cap > 0.0)) continue;
        const int32_t j = head_[a];
        if ((is_sink_[j] != 0) != sink_tree || parent_[j] == kNone) continue;
        const int64_t d = origin_distance(j);
        if (d < best_d) {
          best_d = d;
          best = a;
        }
      }
      if (best >= 0) {
        parent_[i] = best;
        ts_[i] = time_;
        dist_[i] = best_d + 1;
        continue;
      }
      parent_[i] = kNone;  // i becomes free
      for (int32_t a = first_[i]; a < first_[i + 1]; ++a) {
        const int32_t j = head_[a];
        if ((is_sink_[j] != 0) != sink_tree || parent_[j] == kNone) continue;
        const double cap = sink_tree ? rcap_[a] : rcap_[sister_[a]];
        if (cap > 0.0) activate(j);
        const int32_t pa = parent_[j];
        if (pa >= 0 && head_[pa] == i) {
          parent_[j] = kOrphan;
          orphans_.push_back(j);
        }
      }
    }
  }

  int32_t n_ = 0;
  std::vector<int32_t> first_, head_, sister_, forward_;
  std::vector<double> rcap_, tr_cap_;
  std::vector<int32_t> parent_;  // arc toward the parent, or kNone / kTerminal / kOrphan
  std::vector<uint8_t> is_sink_;
  std::vector<int64_t> ts_, dist_;
  std::vector<int32_t> next_;  // active FIFO; -1 = not active
  int32_t queue_first_ = -1, queue_last_ = -1;
  std::deque<int32_t> orphans_;
  double flow_ = 0.0;
  int64_t time_ = 0;
};

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
MaxFlowResult boost_max_flow(const FlowNetwork& net) {
  using Traits = boost::adjacency_list_traits<boost::vecS, boost::vecS, boost::directedS>;
  struct EdgeProps {
    double cap = 0.0;
    double residual = 0.0;
    Traits::edge_descriptor reverse;
  };
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS,
                                      boost::no_property, EdgeProps>;
  const int32_t n = net.num_nodes;
  Graph g(static_cast<size_t>(n) + 2);
  const auto s = static_cast<Traits::vertex_descriptor>(n);
  const auto t = static_cast<Traits::vertex_descriptor>(n + 1);
  auto add_pair = [&g](Traits::vertex_descriptor u, Traits::vertex_descriptor v, double c,
                       double rc) {
    const auto e = boost::add_edge(u, v, g).first;
    const auto r = boost::add_edge(v, u, g).first;
    g[e].cap = c;
    g[r].cap = rc;
    g[e].reverse = r;
    g[r].reverse = e;
  };
  for (int32_t i = 0; i < n; ++i) {
    const auto v = static_cast<Traits::vertex_descriptor>(i);
    if (net.source_caps[i] > 0.0) add_pair(s, v, net.source_caps[i], 0.0);
    if (net.sink_caps[i] > 0.0) add_pair(v, t, net.sink_caps[i], 0.0);
  }
  for (size_t e = 0; e < net.arcs.size(); ++e) {
    add_pair(static_cast<Traits::vertex_descriptor>(net.arcs[e][0]),
             static_cast<Traits::vertex_descriptor>(net.arcs[e][1]), net.caps[e],
             net.reverse_caps[e]);
  }
  const size_t nv = boost::num_vertices(g);
  std::vector<Traits::edge_descriptor> pred(nv);
  std::vector<boost::default_color_type> color(nv);
  std::vector<size_t> dist(nv);
  const auto index = boost::get(boost::vertex_index, g);
  MaxFlowResult result;
  result.flow = boost::boykov_kolmogorov_max_flow(
      g, boost::get(&EdgeProps::cap, g), boost::get(&EdgeProps::residual, g),
      boost::get(&EdgeProps::reverse, g), boost::make_iterator_property_map(pred.begin(), index),
      boost::make_iterator_property_map(color.begin(), index),
      boost::make_iterator_property_map(dist.begin(), index), index, s, t);
  result.sink_side.resize(static_cast<size_t>(n));
  for (int32_t i = 0; i < n; ++i) {
    // Black marks the source tree; white (sink tree) and gray (free) are not reachable.
    result.sink_side[i] = color[static_cast<size_t>(i)] == boost::black_color ? 0 : 1;
  }
  return result;
}
#pragma GCC diagnostic pop

void check_network(const FlowNetwork& net) {
  const size_t n = static_cast<size_t>(net.num_nodes);
  if (net.num_nodes < 0 || net.source_caps.size() != n || net.sink_caps.size() != n ||
      net.caps.size() != net.arcs.size() || net.reverse_caps.size() != net.arcs.size()) {
    throw std::invalid_argument("max_flow: array sizes do not match");
  }
  auto bad = [](double c) { return !(c >= 0.0) || !std::isfinite(c); };
  for (size_t i = 0; i < n; ++i) {
    if (bad(net.source_caps[i]) || bad(net.sink_caps[i])) {
      throw std::invalid_argument("max_flow: terminal capacity negative or not finite");
    }
  }
  for (size_t e = 0; e < net.arcs.size(); ++e) {
    const auto& a = net.arcs[e];
    if (a[0] < 0 || a[1] < 0 || a[0] >= net.num_nodes || a[1] >= net.num_nodes || a[0] == a[1]) {
      throw std::invalid_argument("max_flow: arc " + std::to_string(e) + " out of range or a loop");
    }
    if (bad(net.caps[e]) || bad(net.reverse_caps[e])) {
      throw std::invalid_argument("max_flow: arc capacity negative or not finite");
    }
  }
}

void check_problem(const LabelingProblem& p) {
  if (p.num_nodes < 0 || p.num_labels < 1) {
    throw std::invalid_argument("alpha_expansion: need num_nodes >= 0 and num_labels >= 1");
  }
  if (p.unary.size() != static_cast<size_t>(p.num_nodes) * static_cast<size_t>(p.num_labels) ||
      p.edge_weights.size() != p.edges.size()) {
    throw std::invalid_argument("alpha_expansion: array sizes do not match");
  }
  for (double u : p.unary) {
    if (!std::isfinite(u)) throw std::invalid_argument("alpha_expansion: non-finite unary cost");
  }
  for (size_t e = 0; e < p.edges.size(); ++e) {
    const auto& a = p.edges[e];
    if (a[0] < 0 || a[1] < 0 || a[0] >= p.num_nodes || a[1] >= p.num_nodes || a[0] == a[1]) {
      throw std::invalid_argument("alpha_expansion: edge " + std::to_string(e) +
                                  " out of range or a loop");
    }
    if (!(p.edge_weights[e] >= 0.0) || !std::isfinite(p.edge_weights[e])) {
      throw std::invalid_argument("alpha_expansion: edge weight negative or not finite");
    }
  }
}

void check_labels(const LabelingProblem& p, const std::vector<int32_t>& labels) {
  if (labels.size() != static_cast<size_t>(p.num_nodes)) {
    throw std::invalid_argument("labels: size differs from num_nodes");
  }
  for (int32_t l : labels) {
    if (l < 0 || l >= p.num_labels) throw std::invalid_argument("labels: label out of range");
  }
}

}  // namespace

MaxFlowResult max_flow(const FlowNetwork& network, MaxFlowBackend backend) {
  check_network(network);
  if (backend == MaxFlowBackend::kBoost) return boost_max_flow(network);
  BkSolver solver;
  solver.set_topology(network.num_nodes, network.arcs);
  for (size_t e = 0; e < network.arcs.size(); ++e) {
    solver.set_arc(e, network.caps[e], network.reverse_caps[e]);
  }
  MaxFlowResult result;
  result.flow = solver.solve(network.source_caps.data(), network.sink_caps.data());
  result.sink_side.resize(static_cast<size_t>(network.num_nodes));
  for (int32_t i = 0; i < network.num_nodes; ++i) result.sink_side[i] = solver.sink_side(i);
  return result;
}

double labeling_energy(const LabelingProblem& problem, const std::vector<int32_t>& labels) {
  check_labels(problem, labels);
  const size_t k = static_cast<size_t>(problem.num_labels);
  double energy = 0.0;
  for (size_t i = 0; i < labels.size(); ++i) {
    energy += problem.unary[i * k + static_cast<size_t>(labels[i])];
  }
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    if (labels[problem.edges[e][0]] != labels[problem.edges[e][1]]) {
      energy += problem.edge_weights[e];
    }
  }
  return energy;
}

std::vector<int32_t> argmin_labels(const LabelingProblem& problem) {
  const size_t k = static_cast<size_t>(problem.num_labels);
  if (problem.num_labels < 1 ||
      problem.unary.size() != static_cast<size_t>(problem.num_nodes) * k) {
    throw std::invalid_argument("argmin_labels: unary size differs from num_nodes x num_labels");
  }
  std::vector<int32_t> labels(static_cast<size_t>(problem.num_nodes));
  for (size_t i = 0; i < labels.size(); ++i) {
    const double* u = problem.unary.data() + i * k;
    labels[i] = static_cast<int32_t>(std::min_element(u, u + k) - u);
  }
  return labels;
}

std::vector<int32_t> alpha_expansion(const LabelingProblem& problem, std::vector<int32_t> initial,
                                     int max_cycles, MaxFlowBackend backend) {
  check_problem(problem);
  std::vector<int32_t> labels = initial.empty() ? argmin_labels(problem) : std::move(initial);
  check_labels(problem, labels);
  if (problem.num_labels < 2 || problem.num_nodes == 0) return labels;

  const int32_t n = problem.num_nodes;
  const size_t k = static_cast<size_t>(problem.num_labels);
  BkSolver solver;
  if (backend != MaxFlowBackend::kBoost) solver.set_topology(n, problem.edges);
  FlowNetwork net;  // used by the Boost back end
  net.num_nodes = n;
  net.arcs = problem.edges;
  net.caps.assign(problem.edges.size(), 0.0);
  net.reverse_caps.assign(problem.edges.size(), 0.0);

  std::vector<double> delta(static_cast<size_t>(n));  // cost(switch) - cost(keep) per node
  std::vector<double> source(static_cast<size_t>(n)), sink(static_cast<size_t>(n));
  std::vector<int32_t> proposal(static_cast<size_t>(n));
  double energy = labeling_energy(problem, labels);

  // An expansion that ran on the current labels cannot improve them again: its move was
  // optimal among the alpha-moves from the labels it started on, and every alpha-move from
  // its result is one of those. So an alpha is tried again only after another move changed
  // the labels (`tried_at`: the count of accepted moves when alpha last ran).
  std::vector<int64_t> tried_at(k, -1);
  int64_t moves = 0;
  for (int cycle = 0; cycle < max_cycles; ++cycle) {
    bool changed = false;
    for (int32_t alpha = 0; alpha < problem.num_labels; ++alpha) {
      if (tried_at[static_cast<size_t>(alpha)] == moves) continue;
      // Binary variable x_p: 0 keeps labels[p], 1 takes alpha. Node p on the sink side of the
      // cut means x_p = 1; s->p is cut then, so s->p carries the cost of x_p = 1.
      for (int32_t p = 0; p < n; ++p) {
        const double* u = problem.unary.data() + static_cast<size_t>(p) * k;
        delta[p] = u[alpha] - u[labels[p]];
      }
      for (size_t e = 0; e < problem.edges.size(); ++e) {
        const int32_t p = problem.edges[e][0], q = problem.edges[e][1];
        const double w = problem.edge_weights[e];
        const int32_t lp = labels[p], lq = labels[q];
        // E(xp, xq) = A + (C - A) xp + (D - C) xq + (B + C - A - D)(1 - xp) xq.
        const double a = lp != lq ? w : 0.0;     // keep, keep
        const double b = lp != alpha ? w : 0.0;  // keep, alpha
        const double c = alpha != lq ? w : 0.0;  // alpha, keep
        delta[p] += c - a;
        delta[q] += -c;               // D = 0: both alpha
        const double pq = b + c - a;  // >= 0: Potts is a metric
        if (backend == MaxFlowBackend::kBoost) {
          net.caps[e] = pq;
        } else {
          solver.set_arc(e, pq, 0.0);
        }
      }
      for (int32_t p = 0; p < n; ++p) {
        source[p] = std::max(delta[p], 0.0);
        sink[p] = std::max(-delta[p], 0.0);
      }
      if (backend == MaxFlowBackend::kBoost) {
        net.source_caps = source;
        net.sink_caps = sink;
        const MaxFlowResult cut = boost_max_flow(net);
        for (int32_t p = 0; p < n; ++p) proposal[p] = cut.sink_side[p] ? alpha : labels[p];
      } else {
        solver.solve(source.data(), sink.data());
        for (int32_t p = 0; p < n; ++p) proposal[p] = solver.sink_side(p) ? alpha : labels[p];
      }
      const double next = labeling_energy(problem, proposal);
      if (next < energy - 1e-12 * std::max(1.0, std::abs(energy))) {
        labels.swap(proposal);
        energy = next;
        changed = true;
        ++moves;
      }
      tried_at[static_cast<size_t>(alpha)] = moves;
    }
    if (!changed) break;
  }
  return labels;
}

}  // namespace cefm
