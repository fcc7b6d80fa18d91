//! Every loop of a SPIR-V module counted, to tell exactly when one ran into lavapipe's loop
//! limit: llvmpipe ends a shader's loops after 65,535 turns (gallivm's loop limiter), so a loop that
//! never ends returns there, slowly, where another driver never returns. A frame's time cannot
//! tell that loop from a long finite one (3,000 turns of sin and cos cost as much as 65,535 of a
//! multiply-add); a counter can.
//!
//! llvmpipe's limiter is one count per shader invocation, set to 65,535 when it starts and
//! decremented at the end of every turn of every loop (gallivm's lp_bld_ir_common.c,
//! LP_MAX_TGSI_LOOP_ITERATIONS): litmus's own light loop spends a few turns of it. So the pass
//! adds the same count: in every loop's continue target (once a turn) the Private uint named
//! `TURNS` is incremented and, once it reaches `LIMIT`, the Private bool named `FLAG` is set;
//! both are declared by shaders/varyings.glsl under REPORT_LOOP_LIMIT, which colors the pixel by
//! the bool. Per pixel, where lavapipe counts per group of pixels drawn together: a pixel whose
//! own loops ran `LIMIT` turns is one the limiter cut. Only `litmus grade` on lavapipe draws with
//! it, a few probes: the pass works on glslang's unoptimised output (names kept).

/// The turns a shader invocation's loops take in all before lavapipe ends them, as counted in
/// their continue targets: its limiter starts at 65,535 (LP_MAX_TGSI_LOOP_ITERATIONS); the
/// count of every endless loop of examples/grade/make-class.sh stopped at exactly 65,534, on
/// every pixel of every probe (the light loop's turns included).
pub(crate) const LIMIT: u32 = 65_534;

/// The GLSL name of the bool set once the turns reach `LIMIT`.
pub(crate) const FLAG: &str = "litmus_loop_limit_reached";

/// The GLSL name of the uint counting every loop's turns, zero at the shader's start.
pub(crate) const TURNS: &str = "litmus_loop_turns";

const OP_NAME: u32 = 5;
const OP_TYPE_BOOL: u32 = 20;
const OP_TYPE_INT: u32 = 21;
const OP_CONSTANT: u32 = 43;
const OP_FUNCTION: u32 = 54;
const OP_LOAD: u32 = 61;
const OP_STORE: u32 = 62;
const OP_IADD: u32 = 128;
const OP_LOGICAL_OR: u32 = 166;
const OP_UGREATER_THAN_EQUAL: u32 = 174;
const OP_LOOP_MERGE: u32 = 246;
const OP_SELECTION_MERGE: u32 = 247;
const OP_LABEL: u32 = 248;
const OP_BRANCH: u32 = 249;

/// One instruction's words (its first holds the count and the opcode).
type Inst = Vec<u32>;

fn op(i: &Inst) -> u32 {
    i[0] & 0xffff
}

fn inst(opcode: u32, operands: &[u32]) -> Inst {
    let mut v = Vec::with_capacity(operands.len() + 1);
    v.push(((operands.len() as u32 + 1) << 16) | opcode);
    v.extend_from_slice(operands);
    v
}

/// A literal string's text (OpName's second operand on).
fn string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .take_while(|&b| b != 0)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

fn is_terminator(o: u32) -> bool {
    // OpBranch .. OpUnreachable, OpTerminateInvocation.
    (OP_BRANCH..=255).contains(&o) || o == 4416
}

/// `words` with every loop's turns counted, or why they cannot be (no `FLAG` or `TURNS` in the
/// module: a shader not compiled with REPORT_LOOP_LIMIT; a malformed module).
pub(crate) fn count_loops(words: &[u32]) -> Result<Vec<u32>, String> {
    if words.len() < 5 || words[0] != 0x0723_0203 {
        return Err("not a SPIR-V module".into());
    }
    let mut insts: Vec<Inst> = Vec::new();
    let mut at = 5;
    while at < words.len() {
        let n = (words[at] >> 16) as usize;
        if n == 0 || at + n > words.len() {
            return Err(format!("a malformed instruction at word {at}"));
        }
        insts.push(words[at..at + n].to_vec());
        at += n;
    }
    let named = |name: &str| {
        insts
            .iter()
            .find(|i| op(i) == OP_NAME && i.len() > 2 && string(&i[2..]) == name)
            .map(|i| i[1])
            .ok_or_else(|| format!("no {name} in the module"))
    };
    let (flag, turns) = (named(FLAG)?, named(TURNS)?);
    let type_of = |opcode: u32, operands: &[u32]| {
        insts
            .iter()
            .find(|i| op(i) == opcode && i[2..] == *operands)
            .map(|i| i[1])
    };
    let boolean = type_of(OP_TYPE_BOOL, &[]).ok_or("no bool type")?;
    let uint = type_of(OP_TYPE_INT, &[32, 0]).ok_or("no uint type")?;
    let mut bound = words[3];
    let mut fresh = || {
        bound += 1;
        bound - 1
    };
    let (one, limit) = (fresh(), fresh());
    let constants = [
        inst(OP_CONSTANT, &[uint, one, 1]),
        inst(OP_CONSTANT, &[uint, limit, LIMIT]),
    ];

    // Each block by its label: the index of its terminator.
    let mut ends: std::collections::BTreeMap<u32, usize> = Default::default();
    let mut open = None;
    for (k, i) in insts.iter().enumerate() {
        match op(i) {
            OP_LABEL => open = Some(i[1]),
            o if is_terminator(o) => {
                if let Some(label) = open.take() {
                    ends.insert(label, k);
                }
            }
            _ => {}
        }
    }
    // A turn of any loop: its continue target runs once each (lavapipe's limiter is decremented
    // there too, at the loop's end). The count goes in ahead of the terminator, and ahead of a
    // merge instruction, which must stay next to it.
    let mut before: std::collections::BTreeMap<usize, Vec<Inst>> = Default::default();
    for i in insts.iter().filter(|i| op(i) == OP_LOOP_MERGE) {
        let Some(&end) = ends.get(&i[2]) else {
            return Err(format!("no continue target %{}", i[2]));
        };
        let slot = match op(&insts[end - 1]) {
            OP_LOOP_MERGE | OP_SELECTION_MERGE => end - 1,
            _ => end,
        };
        let (a, b, reached, was, now) = (fresh(), fresh(), fresh(), fresh(), fresh());
        before.entry(slot).or_default().extend([
            inst(OP_LOAD, &[uint, a, turns]),
            inst(OP_IADD, &[uint, b, a, one]),
            inst(OP_STORE, &[turns, b]),
            inst(OP_UGREATER_THAN_EQUAL, &[boolean, reached, b, limit]),
            inst(OP_LOAD, &[boolean, was, flag]),
            inst(OP_LOGICAL_OR, &[boolean, now, was, reached]),
            inst(OP_STORE, &[flag, now]),
        ]);
    }

    let first_function = insts
        .iter()
        .position(|i| op(i) == OP_FUNCTION)
        .ok_or("no function")?;
    let mut out: Vec<u32> = words[..5].to_vec();
    out[3] = bound;
    for (k, i) in insts.iter().enumerate() {
        if k == first_function {
            constants.iter().for_each(|c| out.extend_from_slice(c));
        }
        if let Some(extra) = before.get(&k) {
            extra.iter().for_each(|e| out.extend_from_slice(e));
        }
        out.extend_from_slice(i);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spirv(text: &str) -> Vec<u32> {
        let compiler = crate::gpu::shaderc::Compiler::new().expect("shaderc");
        let options = crate::gpu::glsl::options(&[], &[], false).expect("options");
        compiler
            .spirv(
                text,
                crate::gpu::shaderc::Stage::Fragment,
                "t.frag",
                &options,
            )
            .unwrap_or_else(|e| panic!("{e}"))
            .words()
    }

    /// A for, a while with a continue and a do-while, nested.
    const LOOPS: &str = "#version 450\nlayout(location = 0) out vec4 o;\nlayout(location = 0) flat in int n;\nbool litmus_loop_limit_reached = false;\nuint litmus_loop_turns = 0u;\nvoid main() {\n    float t = 0.0;\n    for (int j = 0; j < n; j++) {\n        int i = 0;\n        while (i < n) { t += 1.0; i++; if (t > 1e9) continue; }\n        do { t -= 0.5; } while (t > 1e9);\n    }\n    o = vec4(t, 0.0, litmus_loop_limit_reached ? 1.0 : 0.0, 1.0);\n}\n";

    fn count(words: &[u32], opcode: u32) -> usize {
        let mut at = 5;
        let mut n = 0;
        while at < words.len() {
            n += usize::from(words[at] & 0xffff == opcode);
            at += (words[at] >> 16) as usize;
        }
        n
    }

    #[test]
    fn every_loop_s_turns_are_counted_in_one_count() {
        let words = spirv(LOOPS);
        assert_eq!(count(&words, OP_LOOP_MERGE), 3);
        let counted = count_loops(&words).unwrap();
        // A turn of each of the three loops: the count incremented and stored, compared with
        // the limit, the flag updated.
        let added = |opcode| count(&counted, opcode) - count(&words, opcode);
        assert_eq!(
            [
                OP_IADD,
                OP_UGREATER_THAN_EQUAL,
                OP_LOGICAL_OR,
                OP_STORE,
                OP_LOAD
            ]
            .map(added),
            [3, 3, 3, 6, 6]
        );
        assert_eq!(added(OP_CONSTANT), 2, "1 and the limit");
        assert_eq!(counted[3], words[3] + 2 + 3 * 5, "the id bound");
        // The module is still valid SPIR-V where the validator is installed (spirv-tools).
        let path = std::env::temp_dir().join(format!("litmus-loops-{}.spv", std::process::id()));
        let bytes: Vec<u8> = counted.iter().flat_map(|w| w.to_le_bytes()).collect();
        std::fs::write(&path, bytes).unwrap();
        if let Ok(o) = std::process::Command::new("spirv-val").arg(&path).output() {
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_module_without_the_count_is_refused() {
        let words = spirv(
            "#version 450\nlayout(location = 0) out vec4 o;\nvoid main() { o = vec4(1.0); }\n",
        );
        assert_eq!(
            count_loops(&words).unwrap_err(),
            format!("no {FLAG} in the module")
        );
        assert!(count_loops(&[1, 2, 3]).is_err());
    }
}
