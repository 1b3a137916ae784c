// The truth recorder's inner loop in C++ (imu_emulator/flight/native_steps.py): at every step,
// read the property nodes into one row of doubles, then step JSBSim once; the same two calls
// jsbsim's Python wrappers make (FGPropertyNode.get_double_value, FGFDMExec.run), so the same
// values, without an interpreter between them.
//
// Only the two non-virtual member functions called are declared; they resolve against the
// symbols the jsbsim wheel's extension module (_jsbsim.so) exports. No member data is used.

namespace JSBSim {
class FGFDMExec {
 public:
  bool Run();
};
}  // namespace JSBSim

class SGPropertyNode {
 public:
  double getDoubleValue() const;
};

extern "C" {

// Row k of `rows` (n doubles from rows + k * n) = the n nodes before the k-th Run(), for
// k = *recorded, ..., *recorded + steps - 1; *recorded counts each row as it is written, so
// the row of a step whose Run() throws is counted. Returns 0, or 1 if Run() threw.
int record_steps(JSBSim::FGFDMExec* fdm, const SGPropertyNode* const* nodes, long n,
                 long steps, double* rows, long* recorded) {
  const long end = *recorded + steps;
  try {
    while (*recorded < end) {
      double* row = rows + *recorded * n;
      for (long j = 0; j < n; ++j) row[j] = nodes[j]->getDoubleValue();
      ++*recorded;
      fdm->Run();
    }
  } catch (...) {
    return 1;
  }
  return 0;
}

// The n nodes' values (checks the pointers against the Python wrappers' reads).
void read_nodes(const SGPropertyNode* const* nodes, long n, double* row) {
  for (long j = 0; j < n; ++j) row[j] = nodes[j]->getDoubleValue();
}

}  // extern "C"
