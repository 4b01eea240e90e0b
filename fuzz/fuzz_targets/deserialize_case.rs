//! The body of the deserialize_* targets (see deserialize_controller.rs).
use super::common::*;

pub fn run(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else { return };
    let bytes = if mode % 2 == 0 {
        rest.to_vec()
    } else {
        let mut b = good_state().to_vec();
        let mut fix = true;
        for rec in rest.chunks_exact(11) {
            let pos = u16::from_le_bytes([rec[1], rec[2]]) as usize % b.len().max(1);
            let value = u64::from_le_bytes(rec[3..11].try_into().unwrap());
            match rec[0] % 4 {
                0 => b = forge_varint(&b, pos, value),
                1 if !b.is_empty() => b[pos] ^= value as u8 | 1,
                1 => {}
                2 => b.truncate(pos),
                _ => fix = false,
            }
        }
        if fix {
            fix_checksum(&mut b);
        }
        b
    };
    restore_and_use(&bytes);
}
