# _blocks.pxi: included by _native.pyx (one compiled module, so every call is inlined);
# the writer's parallel path: the text cut into blocks of rows, formatted by `threads` threads at
# once (the GIL released) and streamed in order, as a pipeline:
#
#   - every thread (the caller's is one of them) takes the next block, formats it into its own
#     buffer (a slot: block j uses slots[j % window]) and, if that block is the next one to be
#     written and no other thread is writing, writes it and every block after it that is ready;
#     so formatting never waits for a batch's slowest block, and writing (a file write releases
#     the GIL) overlaps the other threads' formatting;
#   - at most `window` (2 per thread) blocks are formatted and not yet written: a thread waits
#     for block j - window to be written before it formats block j into that slot, so memory is
#     about 2 * block text per thread, whatever the mesh;
#   - element blocks end after BLOCK_ROWS rows or 3 * BLOCK_ROWS corners, whichever comes first
#     (the cost of an element row is its corners: a block of 64k hexagons is as much work as
#     one of 128k triangles);
#   - nothing is written before `validate()` returned (the caller's thread runs it while the
#     others format the first blocks), so an invalid mesh writes nothing.
# The text is identical to _emit's: every row's text depends only on the row, and an element
# block starts with the change lines due before its first element (those before it were the
# previous block's).

cdef struct Block:
    # One row range of the text: a section's rows [row, end) (section 1..3), or elements [row,
    # end) with the change lines k from `k` up to `k_end` (section 4); formatted into buf.
    int section
    Py_ssize_t row, end, k, k_end
    char* buf
    Py_ssize_t cap, size
    int failed


cdef void _format_block(Src* s, Block* b) noexcept nogil:
    """Block b's text into b.buf (grown as needed); b.failed on running out of memory."""
    cdef Src sb = s[0]
    cdef Cursor c = Cursor(b.section, b.row, b.k, 0, 0.0, 0.0)
    cdef Py_ssize_t q = 0, grown
    cdef char* p
    if b.section <= 3:
        sb.nrows[b.section - 1] = b.end
    else:
        sb.elem_end = b.end
        sb.nk = b.k_end
    while True:
        if b.section <= 3:
            q += _emit_numbers(&sb, &c, b.buf + q, b.cap - q)
        else:
            q += _emit_elements(&sb, &c, b.buf + q, b.cap - q)
        if not c.need:
            break
        grown = b.cap * 2 if b.cap * 2 > q + c.need else q + c.need
        p = <char*>realloc(b.buf, grown)
        if p == NULL:
            b.failed = 1
            return
        b.buf = p
        b.cap = grown
    b.size = q


cdef Py_ssize_t _element_block_end(Src* s, Py_ssize_t e, Py_ssize_t rows) noexcept nogil:
    """Where the element block starting at element e ends: after `rows` elements or 3 * rows
    corners (at least one element), within e's kind."""
    cdef Py_ssize_t x = 0, lo, hi, mid
    cdef int kind = _element_kind(s, e, &x)
    cdef const int64_t* st = s.start[kind]
    cdef int64_t limit = st[x] + 3 * rows
    lo = x + 1
    hi = x + rows if x + rows < s.nelem[kind] else s.nelem[kind]
    while lo < hi:      # the first i in [x + 1, hi] with st[i] >= limit (hi if none)
        mid = lo + (hi - lo) // 2
        if st[mid] >= limit:
            hi = mid
        else:
            lo = mid + 1
    return e + (lo - x)


cdef class _Pipeline:
    """One parallel format: the blocks' plan, the slots, and who has taken / written what."""
    cdef Src* s
    cdef Block* plan            # (n,) every block's range (its buffer fields unused)
    cdef Block* slots           # (window,) block j is formatted into slots[j % window]
    cdef int* ready             # (window,) slot holds a formatted block not yet written
    cdef Py_ssize_t n, window, taken, written, total
    cdef bint valid, writing, stop
    cdef object cond, write, error, run_id

    def __dealloc__(self):
        cdef Py_ssize_t j
        if self.slots != NULL:
            for j in range(self.window):
                free(self.slots[j].buf)
        free(self.slots)
        free(self.plan)
        free(self.ready)

    cdef int setup(self, Src* s, write, Py_ssize_t threads, Py_ssize_t rows) except -1:
        cdef list plan = []
        cdef Py_ssize_t r, a, e, end, k = 0, nel = s.elem_end, j
        import threading
        self.s = s
        self.write = write
        self.cond = threading.Condition()
        for r in range(3):
            for a in range(0, s.nrows[r], rows):
                plan.append((r + 1, a, min(a + rows, s.nrows[r]), 0, 0))
        e = 0
        while True:         # one element block at least: the change lines after the last element
            end = _element_block_end(s, e, rows) if e < nel else nel
            a = k           # the change lines due before element e are the previous block's
            while k < s.nk and (s.change_at[k] < end or end == nel):
                k += 1
            plan.append((4, e, end, a, k))
            e = end
            if e >= nel:
                break
        self.n = len(plan)
        self.window = min(2 * threads, self.n)
        self.plan = <Block*>calloc(self.n, sizeof(Block))
        self.slots = <Block*>calloc(self.window, sizeof(Block))
        self.ready = <int*>calloc(self.window, sizeof(int))
        if self.plan == NULL or self.slots == NULL or self.ready == NULL:
            raise MemoryError()
        for j, (section, a, end, k0, k1) in enumerate(plan):
            self.plan[j].section = section
            self.plan[j].row = a
            self.plan[j].end = end
            self.plan[j].k = k0
            self.plan[j].k_end = k1
        for j in range(self.window):
            self.slots[j].cap = rows * 32 + 4096
            self.slots[j].buf = <char*>malloc(self.slots[j].cap)
            if self.slots[j].buf == NULL:
                raise MemoryError()
        return 0

    cdef Py_ssize_t next_block(self) except -2:
        """The next block for this thread (its slot free), or -1 when there is none or stopped."""
        cdef Py_ssize_t j
        with self.cond:
            while not self.stop and self.window <= self.taken - self.written and self.taken < self.n:
                self.cond.wait()
            if self.stop or self.taken >= self.n:
                return -1
            j = self.taken
            self.taken += 1
            return j

    def work(self, bint timed=True):
        """Take, format and (when in order) write blocks until none is left; errors stop all.
        timed (when profiling): record this thread's CPU time (the caller's thread records its
        own, validation included)."""
        cdef Py_ssize_t j
        cdef Block* b
        cdef bint mine
        started = _thread_clock() if profile is not None and timed else None
        try:
            while True:
                j = self.next_block()
                if j < 0:
                    break
                b = &self.slots[j % self.window]
                b.section = self.plan[j].section
                b.row = self.plan[j].row
                b.end = self.plan[j].end
                b.k = self.plan[j].k
                b.k_end = self.plan[j].k_end
                b.size = 0
                with nogil:
                    _format_block(self.s, b)
                if b.failed:
                    raise MemoryError()
                with self.cond:
                    self.ready[j % self.window] = 1
                    mine = self.valid and not self.writing
                    if mine:
                        self.writing = True
                if mine:
                    self.drain()
        except BaseException as exc:
            self.fail(exc)
        finally:
            if started is not None:
                _record(self.run_id, "format", 0, _thread_clock() - started)

    cdef int drain(self) except -1:
        """Write the ready blocks in order (this thread holds `writing`), until the next is not."""
        cdef Py_ssize_t slot
        while True:
            with self.cond:
                slot = self.written % self.window
                if self.stop or self.written >= self.n or not self.ready[slot]:
                    self.writing = False
                    return 0
            self.total += _write_rows(self.write, self.slots[slot].buf, self.slots[slot].size)
            with self.cond:
                self.ready[slot] = 0
                self.written += 1
                self.cond.notify_all()

    def stop_all(self):
        """Stop every thread after the block in hand (an interrupt while joining them)."""
        self.fail(None)

    cdef void fail(self, exc) noexcept:
        with self.cond:
            if self.error is None:
                self.error = exc
            self.stop = True
            self.cond.notify_all()


cdef Py_ssize_t _format_parallel(Src* s, write, int threads, Py_ssize_t rows, validate) except -1:
    """The header, then the v, vt, vn rows and the elements with their change lines in blocks of
    `rows` rows, formatted by `threads` threads and written in order (see the top of this file);
    validate() (None: nothing) runs first on this thread while the others format."""
    cdef _Pipeline p = _Pipeline.__new__(_Pipeline)
    cdef bint mine
    cdef Py_ssize_t w
    started = _thread_clock() if profile is not None else None
    p.setup(s, write, threads, rows)
    if started is not None:
        _runs[0] += 1
        p.run_id = _runs[0]
    workers = []
    import threading
    try:
        for w in range(1, min(threads, p.n)):
            worker = threading.Thread(target=p.work, daemon=True)
            worker.start()
            workers.append(worker)
        if validate is not None:
            validate()
        if s.hlen:
            write(s.header[:s.hlen])
            p.total += s.hlen
        with p.cond:
            p.valid = True
            mine = not p.writing
            if mine:
                p.writing = True
        if mine:
            p.drain()
    except BaseException as exc:
        p.fail(exc)
    p.work(False)
    if started is not None:
        _record(p.run_id, "format", 0, _thread_clock() - started)
    _join_all(workers, p.stop_all)  # they use s (on format_mesh's stack) until they end
    if p.error is not None:
        raise p.error
    if p.written != p.n:
        raise RuntimeError("internal: the parallel writer stopped early")
    return p.total
