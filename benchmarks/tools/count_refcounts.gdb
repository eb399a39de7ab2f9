# See count_refcounts.py.
set pagination off
handle SIGTRAP stop nopass
run
python
import json, collections
info = json.load(open("refcount_addresses.json"))
counts = collections.Counter()
class Count(gdb.Breakpoint):
    def __init__(self, address, kind):
        super().__init__("*%d" % address, internal=True)
        self.kind = kind
    def stop(self):
        caller = int(gdb.parse_and_eval("*(unsigned long*)$rsp"))
        counts[(self.kind, caller - info["base"])] += 1
        return False
Count(info["incref"], "incref"); Count(info["decref"], "decref")
end
continue
python
totals = collections.Counter()
for (kind, offset), n in counts.items():
    totals[kind] += n
for (kind, offset), n in counts.most_common(20):
    print(f"{kind} at kernel+{offset:#x}: {n}")
print("totals", dict(totals))
end
