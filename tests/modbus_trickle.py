# A Modbus TCP server that answers every request correctly (zeros), a byte at a time every
# GAP s (tests/modbus.sh): a controller that answers slowly. usage: modbus_trickle.py GAP
import socket,threading,time,struct,sys
gap=float(sys.argv[1])
s=socket.socket(); s.setsockopt(socket.SOL_SOCKET,socket.SO_REUSEADDR,1); s.bind(('127.0.0.1',0)); s.listen(16)
print(s.getsockname()[1],flush=True)
def serve(c):
    try:
        while True:
            h=c.recv(7)
            if len(h)<7: return
            tid,pid,ln,unit=struct.unpack('>HHHB',h)
            body=c.recv(ln-1)
            fc=body[0]
            if fc in (3,4):
                n=struct.unpack('>H',body[3:5])[0]
                pdu=bytes([fc,2*n])+b'\0'*(2*n)
            elif fc in (1,2):
                pdu=bytes([fc,1,0])
            else:
                pdu=body[:5]
            resp=struct.pack('>HHHB',tid,0,len(pdu)+1,unit)+pdu
            for b in resp:
                c.send(bytes([b])); time.sleep(gap)
    except Exception: pass
while True:
    c,_=s.accept(); threading.Thread(target=serve,args=(c,),daemon=True).start()
