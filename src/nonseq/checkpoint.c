/*
** Checkpoints of a chunked run (checkpoint.h).
*/
#include "checkpoint.h"

#include <string.h>

#include "../core/alloc.h"
#include "../core/file.h"

static const char magic[8] = {'P', 'Z', 'C', 'K', 'P', 'T', '2', '\n'};

uint64_t pz_ckpt_key(uint64_t h, const void *data, size_t len)
{
	const unsigned char *p = data;
	for (size_t i = 0; i < len; i++) {
		h ^= p[i];
		h *= 0x100000001b3ull;
	}
	return h;
}

static void add_u64(struct pz_buf *b, uint64_t v)
{
	pz_buf_add(b, (const char *)&v, sizeof v);
}

int pz_ckpt_write(const char *path, uint64_t key, const struct pz_fold *f, struct pz_diag_list *dl)
{
	struct pz_buf acc, b;
	pz_buf_init(&acc);
	pz_buf_init(&b);
	int st = f->ops.save(f->ops.ud, f->acc, &acc);
	if (!st && acc.failed)
		st = PZ_ERR_NOMEM;
	pz_buf_add(&b, magic, sizeof magic);
	add_u64(&b, key);
	add_u64(&b, f->n_chunks);
	add_u64(&b, f->next);
	add_u64(&b, (uint64_t)f->n_pend);
	add_u64(&b, (uint64_t)acc.len);
	pz_buf_add(&b, acc.data ? acc.data : "", acc.len);
	for (size_t i = 0; i < f->n_pend; i++) {
		add_u64(&b, f->pend_id[i]);
		add_u64(&b, (uint64_t)f->pend_len[i]);
		pz_buf_add(&b, (const char *)f->pend[i], f->pend_len[i]);
	}
	uint64_t h = pz_ckpt_key(PZ_CKPT_KEY_INIT, b.data ? b.data : "", b.len);
	add_u64(&b, h);
	if (!st && b.failed)
		st = PZ_ERR_NOMEM;
	if (st)
		pz_diag_add(dl, PZ_ERROR, st, path, 0, 0, st == PZ_ERR_NOMEM ? "out of memory" :
		            "the run's state cannot be saved");
	else
		st = pz_file_write_atomic(path, b.data, b.len, dl);
	pz_buf_release(&acc);
	pz_buf_release(&b);
	return st;
}

struct rd {
	const unsigned char *p, *end;
};

static int get_u64(struct rd *r, uint64_t *v)
{
	if ((size_t)(r->end - r->p) < sizeof *v)
		return -1;
	memcpy(v, r->p, sizeof *v);
	r->p += sizeof *v;
	return 0;
}

static int fail(struct pz_diag_list *dl, const char *path, int st, const char *what)
{
	pz_diag_add(dl, PZ_ERROR, st, path, 0, 0, "%s", what);
	return st;
}

int pz_ckpt_read(const char *path, uint64_t key, struct pz_fold *f, struct pz_diag_list *dl)
{
	unsigned char *buf = NULL;
	size_t len = 0;
	int st = pz_file_read(path, &buf, &len, dl);
	if (st)
		return st;
	const char *damaged = "the checkpoint is damaged or incomplete";
	uint64_t h;
	if (len < sizeof magic + 6 * sizeof h || memcmp(buf, magic, sizeof magic)) {
		pz_free(buf);
		return fail(dl, path, PZ_ERR_SYNTAX, "not a petzval checkpoint");
	}
	memcpy(&h, buf + len - sizeof h, sizeof h);
	struct rd r = {buf + sizeof magic, buf + len - sizeof h};
	uint64_t k, n_chunks, next, n_pend, acc_len;
	get_u64(&r, &k);
	get_u64(&r, &n_chunks);
	get_u64(&r, &next);
	get_u64(&r, &n_pend);
	get_u64(&r, &acc_len);
	if (pz_ckpt_key(PZ_CKPT_KEY_INIT, buf, len - sizeof h) != h) {
		pz_free(buf);
		return fail(dl, path, PZ_ERR_SYNTAX, damaged);
	}
	if (k != key || n_chunks != f->n_chunks) {
		pz_free(buf);
		return fail(dl, path, PZ_ERR_RANGE,
		            "the checkpoint belongs to another run (lens, mount, seed, rays or options differ)");
	}
	st = PZ_OK;
	if (next > n_chunks || n_pend > n_chunks - next || acc_len > (size_t)(r.end - r.p))
		st = PZ_ERR_SYNTAX;
	if (!st)
		st = f->ops.load(f->ops.ud, f->acc, r.p, (size_t)acc_len);
	if (!st) {
		r.p += acc_len;
		f->next = next;
	}
	for (uint64_t i = 0; i < n_pend && !st; i++) {
		uint64_t c, bl;
		if (get_u64(&r, &c) || get_u64(&r, &bl) || bl > (size_t)(r.end - r.p) || c < f->next ||
		    c >= n_chunks || pz_fold_has(f, c)) {
			st = PZ_ERR_SYNTAX;
			break;
		}
		st = pz_fold_add(f, c, r.p, (size_t)bl);
		r.p += bl;
	}
	if (!st && r.p != r.end)
		st = PZ_ERR_SYNTAX;
	pz_free(buf);
	if (st) {
		struct pz_fold_ops ops = f->ops;
		void *acc = f->acc;
		pz_fold_release(f);
		pz_fold_init(f, n_chunks, &ops, acc);
		return fail(dl, path, st, st == PZ_ERR_NOMEM ? "out of memory" : damaged);
	}
	return PZ_OK;
}
