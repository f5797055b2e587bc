//! Replay buffers: ring overwrite, field layout, seeded sampling, round-robin over buffers, errors.

use dual_arm_sac::sac::{ReplayBatch, ReplayBuffer, ReplayError, ReplaySet};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn push_numbered(buf: &mut ReplayBuffer, i: usize) {
    let x = i as f32;
    buf.push(
        &[x, x + 0.5],
        &[-x],
        x * 10.0,
        &[x + 1.0, x + 1.5],
        i.is_multiple_of(3),
        i.is_multiple_of(5),
    )
    .unwrap();
}

#[test]
fn ring_keeps_the_newest_transitions_with_fields_apart() {
    let mut buf = ReplayBuffer::new(2, 1, 4);
    for i in 0..6 {
        push_numbered(&mut buf, i);
    }
    assert_eq!((buf.len(), buf.capacity()), (4, 4));
    // Newest first: 5, 4, 3, 2; 0 and 1 were overwritten.
    for (age, i) in [5usize, 4, 3, 2].into_iter().enumerate() {
        let t = buf.get(age).unwrap();
        let x = i as f32;
        assert_eq!(t.obs, &[x, x + 0.5][..]);
        assert_eq!(t.action, &[-x][..]);
        assert_eq!(t.reward, x * 10.0);
        assert_eq!(t.next_obs, &[x + 1.0, x + 1.5][..]);
        assert_eq!(
            (t.terminated, t.truncated),
            (i.is_multiple_of(3), i.is_multiple_of(5))
        );
    }
    assert!(buf.get(4).is_none());
}

#[test]
fn sampling_is_seeded_uniform_and_reuses_the_batch() {
    let mut buf = ReplayBuffer::new(2, 1, 10);
    for i in 0..10 {
        push_numbered(&mut buf, i);
    }
    let mut b1 = ReplayBatch::default();
    let mut b2 = ReplayBatch::default();
    buf.sample_into(&mut ChaCha8Rng::seed_from_u64(7), 5000, &mut b1)
        .unwrap();
    buf.sample_into(&mut ChaCha8Rng::seed_from_u64(7), 5000, &mut b2)
        .unwrap();
    assert_eq!(b1, b2);
    // Each row is one whole transition, and every slot is drawn about 1/10 of the time.
    let mut counts = [0usize; 10];
    for k in 0..b1.len {
        let i = b1.obs[2 * k] as usize;
        assert_eq!(b1.actions[k], -(i as f32));
        assert_eq!(b1.rewards[k], i as f32 * 10.0);
        assert_eq!(b1.next_obs[2 * k], i as f32 + 1.0);
        assert_eq!(b1.terminated[k], f32::from(u8::from(i.is_multiple_of(3))));
        assert_eq!(b1.truncated[k], f32::from(u8::from(i.is_multiple_of(5))));
        counts[i] += 1;
    }
    // Binomial(5000, 0.1): mean 500, sd 21; ±110 is > 5 sd.
    assert!(
        counts.iter().all(|&c| (390..=610).contains(&c)),
        "{counts:?}"
    );
    let cap = b1.obs.capacity();
    buf.sample_into(&mut ChaCha8Rng::seed_from_u64(8), 5000, &mut b1)
        .unwrap();
    assert_eq!(b1.obs.capacity(), cap, "no reallocation on reuse");
    assert_eq!(b1.len, 5000);
}

#[test]
fn sets_sample_buffers_in_turn_and_skip_empty_ones() {
    let mut set = ReplaySet::new(2, 1, 3, 5);
    let mut batch = ReplayBatch::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert_eq!(
        set.sample_into(&mut rng, 4, &mut batch),
        Err(ReplayError::Empty)
    );
    set.push(0, &[0.0, 0.0], &[0.0], 0.0, &[0.0, 0.0], false, false)
        .unwrap();
    set.push(2, &[2.0, 2.0], &[0.0], 0.0, &[0.0, 0.0], false, false)
        .unwrap();
    let used: Vec<usize> = (0..4)
        .map(|_| set.sample_into(&mut rng, 4, &mut batch).unwrap())
        .collect();
    assert_eq!(used, vec![0, 2, 0, 2]);
    assert!(batch.obs.iter().all(|&x| x == 2.0));
    assert_eq!(set.len(), 2);
    assert_eq!(
        set.push(3, &[0.0, 0.0], &[0.0], 0.0, &[0.0, 0.0], false, false),
        Err(ReplayError::NoSuchBuffer { index: 3, count: 3 })
    );
}

#[test]
fn bad_transitions_are_refused_and_not_stored() {
    let mut buf = ReplayBuffer::new(2, 1, 4);
    assert_eq!(
        buf.push(&[0.0], &[0.0], 0.0, &[0.0, 0.0], false, false),
        Err(ReplayError::Length {
            field: "obs",
            expected: 2,
            actual: 1
        })
    );
    assert!(matches!(
        buf.push(&[0.0, 0.0], &[0.0], 0.0, &[0.0, f32::NAN], false, false),
        Err(ReplayError::NonFinite {
            field: "next_obs",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        buf.push(
            &[0.0, 0.0],
            &[0.0],
            f32::INFINITY,
            &[0.0, 0.0],
            false,
            false
        ),
        Err(ReplayError::NonFinite {
            field: "reward",
            ..
        })
    ));
    assert!(buf.is_empty());
}
