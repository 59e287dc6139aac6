//! What naga's runtime checks add to a kernel's inner loops, read from the SPIR-V that naga
//! writes for each shader-check mode, with the options wgpu-hal 30 uses on Vulkan (indices
//! `Restrict`ed, buffers left to the driver's robustBufferAccess2, which lavapipe and NVIDIA's
//! driver both offer; loops bounded unless the module is trusted). No device: this is the
//! static half of the checked/unchecked question, beside the timings that give the other half.
//!
//! For every innermost loop that calls the pair test, in any function of the module, it counts
//! the instructions on the shortest path through one iteration (header to back edge: a miss of
//! every pair test, the path nearly every iteration of a pair loop takes), calls inlined.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::stats::{fmt_ratio, fmt_sig};

use anyhow::{anyhow, bail, Context, Result};
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::kernels::KernelId;

const OP_LABEL: u16 = 248;
const OP_LOOP_MERGE: u16 = 246;
const OP_SELECTION_MERGE: u16 = 247;
const OP_BRANCH: u16 = 249;
const OP_BRANCH_CONDITIONAL: u16 = 250;
const OP_SWITCH: u16 = 251;
const OP_FUNCTION: u16 = 54;
const OP_FUNCTION_END: u16 = 56;
const OP_NAME: u16 = 5;
const OP_LINE: u16 = 8;
const OP_FUNCTION_CALL: u16 = 57;
const OP_NO_LINE: u16 = 317;

/// The pair loops of a kernel: the innermost loops that call the pair test.
pub fn pair_loops(kernel: KernelId, wg: u32, checks: ShaderChecks) -> Result<Vec<PairLoop>> {
    let words = spirv_of(kernel, wg, checks)?;
    loops_of(&words).with_context(|| format!("reading the SPIR-V of {} ({checks})", kernel.name()))
}

fn spirv_of(kernel: KernelId, wg: u32, checks: ShaderChecks) -> Result<Vec<u32>> {
    let source = kernel.shader().source();
    let module = naga::front::wgsl::parse_str(&source)
        .map_err(|e| anyhow!("{}: {}", kernel.name(), e.emit_to_string(&source)))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| anyhow!("{}: {}", kernel.name(), e.emit_to_string(&source)))?;
    let mut constants = naga::back::PipelineConstants::default();
    constants.insert("WG".into(), f64::from(wg));
    let (module, info) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, "main")),
        &constants,
    )
    .map_err(|e| anyhow!("{}: overrides: {e}", kernel.name()))?;
    let restrict = checks != ShaderChecks::Unchecked;
    let policy = |on: bool| {
        if on {
            naga::proc::BoundsCheckPolicy::Restrict
        } else {
            naga::proc::BoundsCheckPolicy::Unchecked
        }
    };
    let options = naga::back::spv::Options {
        lang_version: (1, 6),
        // DEBUG for the functions' names (OpName); its OpLine and OpSource are not counted.
        flags: naga::back::spv::WriterFlags::DEBUG,
        bounds_check_policies: naga::proc::BoundsCheckPolicies {
            index: policy(restrict),
            buffer: naga::proc::BoundsCheckPolicy::Unchecked,
            image_load: naga::proc::BoundsCheckPolicy::Unchecked,
            binding_array: naga::proc::BoundsCheckPolicy::Unchecked,
        },
        zero_initialize_workgroup_memory:
            naga::back::spv::ZeroInitializeWorkgroupMemoryMode::Native,
        force_loop_bounding: checks == ShaderChecks::Checked,
        // `ShaderRuntimeChecks::unchecked()` also drops the integer-division checks.
        emit_int_div_checks: checks != ShaderChecks::Unchecked,
        ..Default::default()
    };
    let pipeline = naga::back::spv::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: "main".into(),
    };
    naga::back::spv::write_vec(&module, &info, &options, Some(&pipeline))
        .map_err(|e| anyhow!("{}: SPIR-V: {e}", kernel.name()))
}

/// One basic block: its label, the instructions it executes, the functions it calls, and its
/// successors.
struct Block {
    label: u32,
    ops: usize,
    calls: Vec<u32>,
    succ: Vec<u32>,
    /// The loop this block heads: its merge block.
    merge: Option<u32>,
}

/// A module's functions by id, each as its blocks in the order naga writes them (structured:
/// a loop's blocks lie between its header and its merge block), and the debug names.
struct Module {
    funcs: BTreeMap<u32, Vec<Block>>,
    /// Debug names, by id (the writer's DEBUG flag).
    names: BTreeMap<u32, String>,
}

fn parse(words: &[u32]) -> Result<Module> {
    if words.len() < 5 || words[0] != 0x0723_0203 {
        bail!(
            "not a SPIR-V module (magic {:#x})",
            words.first().unwrap_or(&0)
        );
    }
    let mut funcs = BTreeMap::new();
    let mut names = BTreeMap::new();
    let mut cur: Option<(u32, Vec<Block>)> = None;
    let mut i = 5;
    while i < words.len() {
        let count = (words[i] >> 16) as usize;
        let op = (words[i] & 0xffff) as u16;
        if count < 1 || i + count > words.len() {
            bail!("a malformed instruction at word {i}");
        }
        let operands = &words[i + 1..i + count];
        let at_least = |k: usize| {
            if operands.len() < k {
                Err(anyhow!(
                    "opcode {op} at word {i} with {} operands",
                    operands.len()
                ))
            } else {
                Ok(())
            }
        };
        match op {
            OP_NAME => {
                at_least(2)?;
                let bytes: Vec<u8> = operands[1..].iter().flat_map(|w| w.to_le_bytes()).collect();
                let end = bytes.iter().position(|b| *b == 0).unwrap_or(bytes.len());
                names.insert(
                    operands[0],
                    String::from_utf8_lossy(&bytes[..end]).into_owned(),
                );
            }
            OP_FUNCTION => {
                at_least(2)?;
                cur = Some((operands[1], Vec::new()));
            }
            OP_FUNCTION_END => {
                if let Some((id, blocks)) = cur.take() {
                    funcs.insert(id, blocks);
                }
            }
            OP_LABEL => {
                at_least(1)?;
                if let Some((_, f)) = cur.as_mut() {
                    f.push(Block {
                        label: operands[0],
                        ops: 0,
                        calls: Vec::new(),
                        succ: Vec::new(),
                        merge: None,
                    });
                }
            }
            _ => {
                let Some(b) = cur.as_mut().and_then(|(_, f)| f.last_mut()) else {
                    i += count;
                    continue;
                };
                match op {
                    OP_LOOP_MERGE => {
                        at_least(2)?;
                        b.merge = Some(operands[0]);
                    }
                    OP_SELECTION_MERGE | OP_LINE | OP_NO_LINE => {}
                    OP_FUNCTION_CALL => {
                        // Counted as the callee's instructions: the driver inlines it.
                        at_least(3)?;
                        b.calls.push(operands[2]);
                    }
                    OP_BRANCH => {
                        at_least(1)?;
                        b.ops += 1;
                        b.succ.push(operands[0]);
                    }
                    OP_BRANCH_CONDITIONAL => {
                        at_least(3)?;
                        b.ops += 1;
                        b.succ.extend(&operands[1..3]);
                    }
                    OP_SWITCH => {
                        at_least(2)?;
                        b.ops += 1;
                        b.succ.push(operands[1]);
                        b.succ.extend(operands[2..].iter().skip(1).step_by(2));
                    }
                    _ => b.ops += 1,
                }
            }
        }
        i += count;
    }
    Ok(Module { funcs, names })
}

impl Module {
    /// A block's instructions with its calls inlined; None where it calls a function with a
    /// loop, whose iterations a path cannot count.
    fn weight(&self, b: &Block, memo: &mut BTreeMap<u32, Option<usize>>) -> Result<Option<usize>> {
        let mut w = b.ops;
        for c in &b.calls {
            match self.function_cost(*c, memo)? {
                Some(k) => w += k,
                None => return Ok(None),
            }
        }
        Ok(Some(w))
    }

    /// The fewest instructions from a loop-free function's first block to a return; None for
    /// a function with a loop.
    fn function_cost(
        &self,
        id: u32,
        memo: &mut BTreeMap<u32, Option<usize>>,
    ) -> Result<Option<usize>> {
        if let Some(c) = memo.get(&id) {
            return Ok(*c);
        }
        let f = self
            .funcs
            .get(&id)
            .ok_or_else(|| anyhow!("a call of %{id}, which is not defined"))?;
        if f.iter().any(|b| b.merge.is_some()) {
            memo.insert(id, None);
            return Ok(None);
        }
        let w: Vec<Option<usize>> = f
            .iter()
            .map(|b| self.weight(b, memo))
            .collect::<Result<_>>()?;
        let c = shortest(f, &w, &labels(f), 0, |b| b.succ.is_empty().then_some(0))?;
        memo.insert(id, c);
        Ok(c)
    }
}

fn labels(f: &[Block]) -> BTreeMap<u32, usize> {
    f.iter().enumerate().map(|(i, b)| (b.label, i)).collect()
}

/// One pair loop: the function it is in, its place among that function's innermost loops,
/// and the instructions on the shortest path through one iteration (calls inlined).
#[derive(Debug, Clone, PartialEq)]
pub struct PairLoop {
    pub function: String,
    pub index: usize,
    /// Pair tests per iteration (calls of the pair test in the loop's blocks).
    pub tests: usize,
    pub instructions: usize,
}

/// Every innermost loop that calls the pair test `is_colliding`, in the order of the module.
fn loops_of(words: &[u32]) -> Result<Vec<PairLoop>> {
    let m = parse(words)?;
    let mut memo = BTreeMap::new();
    let mut out = Vec::new();
    for (id, f) in &m.funcs {
        let at = labels(f);
        let mut index = 0;
        for (h, head) in f.iter().enumerate() {
            let Some(merge) = head.merge else { continue };
            let end = *at
                .get(&merge)
                .ok_or_else(|| anyhow!("loop merge block %{merge} not in its function"))?;
            if end <= h {
                bail!("loop header %{} after its merge block", head.label);
            }
            let body = &f[h..end];
            if body[1..].iter().any(|b| b.merge.is_some()) {
                continue; // not innermost
            }
            index += 1;
            let tests = body
                .iter()
                .flat_map(|b| &b.calls)
                .filter(|c| m.names.get(c).is_some_and(|n| n == PAIR_TEST))
                .count();
            if tests == 0 {
                continue;
            }
            let w: Vec<Option<usize>> = body
                .iter()
                .map(|b| m.weight(b, &mut memo))
                .collect::<Result<_>>()?;
            let header = head.label;
            let n = shortest(body, &w, &at, h, |b| b.succ.contains(&header).then_some(0))?
                .ok_or_else(|| anyhow!("loop %{header} has no back edge that a path can count"))?;
            out.push(PairLoop {
                function: m.names.get(id).cloned().unwrap_or_else(|| format!("%{id}")),
                index,
                tests,
                instructions: n,
            });
        }
    }
    Ok(out)
}

/// The pair test's function in `shaders/pair_test.wgsl`.
const PAIR_TEST: &str = "is_colliding";

/// The fewest instructions from `blocks[0]` through the blocks to one that `end` accepts
/// (plus what `end` adds), forward branches only (a branch to an earlier block is a back
/// edge, and one outside `blocks` leaves them). `w` are the blocks' weights (None:
/// impassable); `at` gives each label's index in the function, `base` that of `blocks[0]`.
/// Structured SPIR-V lists a block before the blocks it branches to, back edges aside.
fn shortest(
    blocks: &[Block],
    w: &[Option<usize>],
    at: &BTreeMap<u32, usize>,
    base: usize,
    end: impl Fn(&Block) -> Option<usize>,
) -> Result<Option<usize>> {
    let mut best: Vec<Option<usize>> = vec![None; blocks.len()];
    best[0] = Some(0);
    let mut done = None::<usize>;
    for k in 0..blocks.len() {
        let (Some(d), Some(wk)) = (best[k], w[k]) else {
            continue;
        };
        let d = d + wk;
        if let Some(e) = end(&blocks[k]) {
            done = Some(done.map_or(d + e, |x| x.min(d + e)));
        }
        for s in &blocks[k].succ {
            let Some(j) = at
                .get(s)
                .map(|j| j.wrapping_sub(base))
                .filter(|j| *j < blocks.len())
            else {
                continue;
            };
            if j > k {
                best[j] = Some(best[j].map_or(d, |b| b.min(d)));
            }
        }
    }
    Ok(done)
}

/// The workgroup size the loops are read at (the sweeps' default for detection); the pair
/// loops' instructions do not depend on it.
pub const WG: u32 = 256;

/// One kernel's pair loops in the three modes, loop by loop.
pub struct KernelLoops {
    pub kernel: KernelId,
    /// (loop, checked, bounds-only, unchecked instructions).
    pub loops: Vec<(PairLoop, usize, usize, usize)>,
}

/// The pair loops of every detection kernel that may be trusted, in the three modes, read once
/// per process (the collision page and the targets both use them).
pub fn detection_loops() -> Result<&'static [KernelLoops]> {
    static LOOPS: std::sync::OnceLock<Result<Vec<KernelLoops>, String>> =
        std::sync::OnceLock::new();
    LOOPS
        .get_or_init(|| read_detection_loops().map_err(|e| format!("{e:#}")))
        .as_deref()
        .map_err(|e| anyhow!("{e}"))
}

fn read_detection_loops() -> Result<Vec<KernelLoops>> {
    let mut out = Vec::new();
    for k in KernelId::ALL {
        if !(k.is_detection() && k.allows_unchecked()) {
            continue;
        }
        let c = pair_loops(k, WG, ShaderChecks::Checked)?;
        let b = pair_loops(k, WG, ShaderChecks::BoundsOnly)?;
        let u = pair_loops(k, WG, ShaderChecks::Unchecked)?;
        if c.len() != b.len() || c.len() != u.len() {
            bail!(
                "{}: {} pair loops checked, {} bounds-only, {} unchecked",
                k.name(),
                c.len(),
                b.len(),
                u.len()
            );
        }
        let loops = c
            .into_iter()
            .zip(b)
            .zip(u)
            .map(|((c, b), u)| {
                let n = (c.instructions, b.instructions, u.instructions);
                (c, n.0, n.1, n.2)
            })
            .collect();
        out.push(KernelLoops { kernel: k, loops });
    }
    Ok(out)
}

/// collision-v3's main off-diagonal pair loop, the one with the most tests per iteration (the
/// last of those): (tests, checked, bounds-only, unchecked).
pub fn v3_pair_loop(all: &[KernelLoops]) -> Option<(usize, usize, usize, usize)> {
    let k = all.iter().find(|k| k.kernel == KernelId::CollisionV3)?;
    k.loops
        .iter()
        .max_by_key(|x| x.0.tests)
        .map(|(l, c, b, u)| (l.tests, *c, *b, *u))
}

/// The collision page's subsection: what naga's checks add to each pair loop.
pub fn write_section(s: &mut String) -> Result<()> {
    let all = detection_loops()?;
    s.push_str(
        "### What naga's checks add to the pair loops\n\n\
         Read from the SPIR-V that naga 30.0.2 writes for each mode (`xtask/src/spirv.rs`, no \
         device), with wgpu-hal's Vulkan options: `checked` clamps array indices (buffers are \
         left to the driver's robustBufferAccess2) and bounds every loop with a 64-bit \
         counter; `bounds-only` clamps without the counter; `unchecked` does neither. Counted: \
         the instructions on the shortest path through one iteration of each innermost loop \
         that calls the pair test, which is a miss, the path nearly every test takes; calls \
         inlined. These are SPIR-V instructions before the driver's compiler, which removes \
         some (the loads and stores of the loop variable among them), so they say where the \
         checks' instructions are, not how many machine instructions remain.\n\n\
         | kernel | loop | tests per iteration | checked | bounds-only | unchecked | the loop \
         bounding adds | the index clamps add | unchecked / checked |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for k in all {
        for (l, c, b, u) in &k.loops {
            let _ = writeln!(
                s,
                "| {} | `{}` #{} | {} | {c} | {b} | {u} | {} | {} | {} |",
                k.kernel.name(),
                l.function,
                l.index,
                l.tests,
                *c as i64 - *b as i64,
                *b as i64 - *u as i64,
                fmt_ratio(*u as f64 / *c as f64)
            );
        }
    }
    if let Some((t, c, b, u)) = v3_pair_loop(all) {
        let (counter, clamps) = (c as i64 - b as i64, b as i64 - u as i64);
        let larger = match counter.cmp(&clamps) {
            std::cmp::Ordering::Greater => "the counter, not the index clamps, is the larger cost",
            std::cmp::Ordering::Less => "the index clamps, not the counter, are the larger cost",
            std::cmp::Ordering::Equal => "the counter and the index clamps cost alike",
        };
        let _ = writeln!(
            s,
            "\nIn collision-v3's main off-diagonal loop ({t} tests per iteration) the loop \
             bounding adds {counter} instructions per iteration and the index clamps {clamps}: if \
             the loop is bound by instruction issue, the checked kernel runs at about {} of the \
             unchecked one's rate, and {larger}. Per test, the path is {} instructions checked \
             and {} unchecked.\n",
            fmt_ratio(u as f64 / c as f64),
            fmt_sig(c as f64 / t as f64, 3),
            fmt_sig(u as f64 / t as f64, 3)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checks_add_instructions_to_collision_v3s_pair_loops_and_trusting_removes_them() {
        let loops = |c| pair_loops(KernelId::CollisionV3, 256, c).unwrap();
        let (checked, bounds, unchecked) = (
            loops(ShaderChecks::Checked),
            loops(ShaderChecks::BoundsOnly),
            loops(ShaderChecks::Unchecked),
        );
        // The diagonal loop and the off-diagonal loop of one chunk of eight tests, in `main`.
        let tests: Vec<usize> = checked.iter().map(|l| l.tests).collect();
        assert_eq!(tests, [1, 8], "{checked:?}");
        assert!(checked.iter().all(|l| l.function == "main"), "{checked:?}");
        for i in 0..2 {
            let (c, b, u) = (
                checked[i].instructions,
                bounds[i].instructions,
                unchecked[i].instructions,
            );
            assert!(
                u < b && b < c,
                "loop {i}: {u} unchecked, {b} bounds-only, {c} checked"
            );
        }
        // One chunk of eight tests shares one index clamp and one iteration's counter: the
        // checks add fewer instructions to the whole chunk than to one test of the diagonal
        // loop, whose every read is clamped and whose every test pays the counter.
        let added = |i: usize| checked[i].instructions - unchecked[i].instructions;
        assert!(added(1) < added(0), "{checked:?} {unchecked:?}");
    }
}
