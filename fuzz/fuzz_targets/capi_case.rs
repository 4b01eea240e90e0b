//! The body of the capi_* targets: the input is read as a sequence of operations, one byte of
//! opcode and its arguments from the bytes that follow (missing bytes read as zero). Values are
//! raw: any f64 (NaN, infinities, 1e308) and any i32 (huge sizes), so that allocation aborts
//! (-malloc_limit_mb) and long loops (-timeout) show up as libFuzzer failures.
use super::common::*;

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        let n = N.min(self.0.len());
        out[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn small(&mut self) -> f64 {
        // a moderate value most of the time, a raw one otherwise
        let b = self.u8();
        if b < 200 { (b as f64 - 100.0) / 25.0 } else { self.f64() }
    }
}

pub fn run(data: &[u8]) {
    let m = model();
    let reals: Vec<u32> = m.vars.iter().filter(|v| v.kind == "Real").map(|v| v.vr).collect();
    let ints: Vec<u32> = m.vars.iter().filter(|v| v.kind == "Integer").map(|v| v.vr).collect();
    let bools: Vec<u32> = m.vars.iter().filter(|v| v.kind == "Boolean").map(|v| v.vr).collect();
    let h0 = if vr("horizon").is_some() { 0.01 } else { 0.001 };
    let mut inst = Inst::new();
    let mut states: [FmuState; 4] = [std::ptr::null_mut(); 4];
    let mut buffer: Option<Vec<u8>> = None;
    let mut input = Bytes(data);
    let mut ops = 0;
    while !input.0.is_empty() && ops < 200 {
        ops += 1;
        match input.u8() % 16 {
            0 => {
                let tol = input.u8();
                let tol = if tol % 2 == 0 { None } else { Some(input.f64()) };
                let start = if input.u8() % 4 == 0 { input.f64() } else { 0.0 };
                inst.setup(tol, start);
            }
            1 => {
                inst.enter();
            }
            2 => {
                inst.exit();
            }
            3 => {
                let k = input.u8();
                let h = if k < 250 { h0 * (1 + k % 10) as f64 } else { input.f64() };
                let t = if input.u8() < 250 { inst.time } else { input.f64() };
                inst.step(t, h);
            }
            4 => {
                inst.terminate();
            }
            5 => {
                inst.reset();
            }
            6 => {
                let vr = reals[input.u8() as usize % reals.len()];
                let x = input.small();
                inst.set_real(vr, x);
            }
            7 => {
                let vr = ints[input.u8() as usize % ints.len().max(1)];
                let b = input.u8();
                let x = if b < 128 { b as i32 % 16 } else { input.i32() };
                inst.set_integer(vr, x);
            }
            8 => {
                if !bools.is_empty() {
                    let vr = bools[input.u8() as usize % bools.len()];
                    let x = input.u8() as i32 % 3;
                    inst.set_boolean(vr, x);
                }
            }
            9 | 15 => {
                inst.read_all();
            }
            10 => {
                let k = input.u8() as usize % 4;
                inst.get_state(&mut states[k]);
            }
            11 => {
                let k = input.u8() as usize % 4;
                inst.set_state(states[k]);
            }
            12 => {
                let k = input.u8() as usize % 4;
                inst.free_state(&mut states[k]);
            }
            13 => {
                let k = input.u8() as usize % 4;
                if !states[k].is_null() {
                    buffer = inst.serialize(states[k]);
                }
            }
            _ => {
                if let Some(b) = &buffer {
                    let mut b = b.clone();
                    let edit = input.u8();
                    if edit % 2 == 1 && !b.is_empty() {
                        let pos = u16::from_le_bytes(input.take()) as usize % b.len();
                        let value = u64::from_le_bytes(input.take());
                        b = forge_varint(&b, pos, value);
                        fix_checksum(&mut b);
                    }
                    let k = input.u8() as usize % 4;
                    inst.deserialize(&b, &mut states[k]);
                }
            }
        }
    }
    for s in states.iter_mut() {
        if !s.is_null() {
            inst.free_state(s);
        }
    }
}
